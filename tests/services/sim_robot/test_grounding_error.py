"""The evaluator's grounding error: measured features against the truth, matched by name or
by type, robot-state and fixed features skipped."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.grounding import Evidence, GroundedAxis, GroundedKeypoint, Grounding
from common.contracts.robot import ResetRequest
from services.sim_robot.grounding_error import axis_type, grounding_errors, keypoint_type
from services.sim_robot.scenes import parts
from services.sim_robot.scenes.clutter import distractor_centers
from services.sim_robot.sim import SimRobot

GEOMETRIC = Evidence(method="geometric")
TRUE_KEYPOINTS = {
    "black_nut_top_center": np.array([0.5, 0.1, 0.03]),
    "bolt_top_center": np.array([0.6, -0.1, 0.05]),
    "ball_body_center": np.array([0.4, 0.0, 0.03]),
}
TRUE_AXES = {"surface_normal(drawer_front_center)": np.array([0.0, 1.0, 0.0])}


def keypoint(position, method="geometric"):
    return GroundedKeypoint(position=tuple(position), evidence=Evidence(method=method))


def test_types_are_the_part_and_the_function():
    assert keypoint_type("black_nut_top_center") == "top_center"
    assert keypoint_type("eef_tcp") == "eef_tcp"
    assert axis_type("surface_normal(drawer_front_center)") == "surface_normal"


def test_errors_by_name_by_type_and_only_for_measured_features():
    tilt = np.radians(10.0)
    grounding = Grounding(
        keypoints={
            "ball_body_center": keypoint([0.405, 0.0, 0.03]),
            "nut_top_center": keypoint([0.5, 0.1, 0.04]),  # detector words: matched by type
            "eef_tcp": keypoint([0.0, 0.0, 0.0], method="robot_state"),
        },
        axes={
            "surface_normal(drawer_front_center)": GroundedAxis(
                vector=(0.0, -np.cos(tilt), np.sin(tilt)), evidence=Evidence(method="normal_fit")
            ),
            "world_z": GroundedAxis(vector=(0.0, 0.0, 1.0), evidence=Evidence(method="fixed")),
        },
    )
    errors = grounding_errors(grounding, TRUE_KEYPOINTS, TRUE_AXES)
    assert set(errors) == {
        "keypoint_error_m/body_center/ball_body_center",
        "keypoint_error_m/top_center/nut_top_center",
        "axis_error_deg/surface_normal/surface_normal(drawer_front_center)",
    }
    assert errors["keypoint_error_m/body_center/ball_body_center"] == pytest.approx(0.005)
    assert errors["keypoint_error_m/top_center/nut_top_center"] == pytest.approx(0.01)
    # a flipped normal is the same line; the 10° tilt remains
    angle = errors["axis_error_deg/surface_normal/surface_normal(drawer_front_center)"]
    assert angle == pytest.approx(10.0)


def test_a_numbered_instance_is_matched_to_the_nearest_of_its_kind():
    """The pipeline numbers trash pieces left to right in the image, the scene in its own
    order: "trash 1" seen is the scene's trash 2 here, 3 mm off (not the 10 cm to trash 1)."""
    truth = {
        "trash_1_body_center": np.array([0.5, 0.1, 0.01]),
        "trash_2_body_center": np.array([0.5, 0.0, 0.01]),
        "ball_body_center": np.array([0.5, 0.003, 0.01]),
    }
    grounding = Grounding(keypoints={"trash_1_body_center": keypoint([0.5, 0.003, 0.01])})
    errors = grounding_errors(grounding, truth, {})
    assert errors["keypoint_error_m/body_center/trash_1_body_center"] == pytest.approx(0.003)
    truth.pop("trash_2_body_center")  # only another kind nearer: the same name still counts
    errors = grounding_errors(grounding, truth, {})
    assert errors["keypoint_error_m/body_center/trash_1_body_center"] == pytest.approx(0.097)


def test_a_feature_without_a_truth_of_its_type_is_not_scored():
    grounding = Grounding(keypoints={"mug_handle_center": keypoint([0.3, 0.3, 0.1])})
    assert grounding_errors(grounding, TRUE_KEYPOINTS, TRUE_AXES) == {}


def test_distractors_have_a_true_body_center_inside_their_box():
    """A distractor the Vision Module grounds is scored against its own centre, never against
    a task object's that happens to share the part word."""
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="separate_objects", seed=3, condition="realistic"))
        scene = robot.scene
        centers = distractor_centers(scene)
        distractors = [o for o in scene.objects if o.body.startswith("distractor_")]
        assert distractors and set(centers) == {f"{o.label}_body_center" for o in distractors}
        for obj in distractors:
            center = centers[f"{obj.label}_body_center"]
            body = parts.body_pos(scene.data, obj.body)
            assert np.linalg.norm(center[:2] - body[:2]) < 0.08
            assert 0.0 < center[2] < body[2] + 0.1
