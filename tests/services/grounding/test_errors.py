"""Unknown objects, unknown parts and degenerate axes are errors that say what is wrong."""

from __future__ import annotations

import pytest

from common.contracts.errors import GroundingError
from common.runtime.settings import GroundingSettings
from services.grounding.vision import VisionModule
from tests.services.grounding.helpers import skill_for


@pytest.fixture(scope="module")
def basket_scene(renders):
    return renders.get("ball_basket", 0).observation


def ground(observation, features):
    return VisionModule(GroundingSettings()).ground(skill_for(features), observation).grounding


def failure(observation, features) -> str:
    with pytest.raises(GroundingError) as info:
        ground(observation, features)
    return str(info.value)


def test_unknown_object_lists_visible_labels(basket_scene):
    message = failure(basket_scene, ["mug_handle_center", "ball_body_center"])
    assert "mug_handle_center" in message and "unknown object" in message
    assert "visible: ball, basket, table" in message
    assert "ball_body_center" not in message  # only what failed is named


def test_unknown_part_names_the_word_and_the_vocabulary(basket_scene):
    message = failure(basket_scene, ["basket_spout_center"])
    assert "basket_spout_center" in message and "'spout'" in message
    assert "rim" in message and "handle" in message


def test_parts_that_do_not_apply(basket_scene):
    assert "no handle visible on 'basket'" in failure(basket_scene, ["basket_handle_center"])
    assert "has no open side" in failure(basket_scene, ["basket_lip_center"])
    message = failure(basket_scene, ["ball_edge_center"])
    assert "not in the gripper" in message and "ball" in message


def test_degenerate_axes_name_the_feature(basket_scene):
    message = failure(basket_scene, ["along(ball_body_center,ball_body_center)"])
    assert "along(ball_body_center,ball_body_center) is degenerate" in message
    assert "mm apart" in message
    message = failure(basket_scene, ["crossprod(world_z,-world_z)"])
    assert "crossprod(world_z,-world_z) is degenerate" in message and "parallel" in message
    message = failure(basket_scene, ["edge_tangent(ball_body_center)"])
    assert "edge_tangent(ball_body_center) is degenerate" in message
    message = failure(basket_scene, ["surface_normal(eef_tcp)"])
    assert "surface_normal(eef_tcp)" in message


def test_an_axis_on_a_failed_keypoint_says_why(basket_scene):
    message = failure(basket_scene, ["surface_normal(mug_top_center)"])
    assert "mug_top_center" in message and "surface_normal(mug_top_center)" in message
    assert "could not ground 2 feature(s)" in message


def test_eef_and_world_features_come_from_robot_state_and_base(basket_scene):
    grounding = ground(basket_scene, ["eef_tcp", "eef_z", "world_x", "-world_z"])
    tcp = grounding.keypoints["eef_tcp"]
    assert tcp.evidence.method == "robot_state"
    assert tcp.position == pytest.approx(basket_scene.robot_state.tcp_pose.position)
    assert grounding.axes["eef_z"].vector == pytest.approx((0.0, 0.0, -1.0), abs=1e-3)
    assert grounding.axes["world_x"].evidence.method == "fixed"
    assert grounding.axes["-world_z"].vector == pytest.approx((0.0, 0.0, -1.0))
