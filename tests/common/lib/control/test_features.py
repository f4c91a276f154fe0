"""Run-time feature values and attachment (common.lib.control.features)."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.errors import ValidationFailedError
from common.contracts.features import parse_feature
from common.lib.control.features import Reference
from common.lib.geometry import arrays_to_pose, rotation_about
from tests.common.lib.control.helpers import DOWN, features_at, table

f = parse_feature

ENTRIES = {
    **table(
        cup_handle_center=((0.5, 0.1, 0.05), "cup"),
        cup_rim_center=((0.55, 0.1, 0.1), "cup"),
        box_rim_center=((0.6, -0.2, 0.1), "box"),
    ),
    **table(**{"surface_normal(cup_rim_center)": ((0.0, 0.0, 1.0), "cup")}),
    **table(**{"edge_tangent(box_rim_center)": ((1.0, 0.0, 0.0), None)}),
}


def test_every_feature_type_has_its_value():
    features = features_at(ENTRIES, tcp=(0.4, 0.0, 0.3))
    np.testing.assert_allclose(features.point(f("eef_tcp")), [0.4, 0.0, 0.3])
    np.testing.assert_allclose(features.point(f("cup_rim_center")), [0.55, 0.1, 0.1])
    np.testing.assert_allclose(features.axis(f("eef_x")), [1, 0, 0])
    np.testing.assert_allclose(features.axis(f("eef_y")), [0, -1, 0])
    np.testing.assert_allclose(features.axis(f("eef_z")), [0, 0, -1])
    np.testing.assert_allclose(features.axis(f("world_y")), [0, 1, 0])
    np.testing.assert_allclose(features.axis(f("surface_normal(cup_rim_center)")), [0, 0, 1])
    np.testing.assert_allclose(features.axis(f("edge_tangent(box_rim_center)")), [1, 0, 0])
    along = features.axis(f("along(cup_rim_center,box_rim_center)"))
    np.testing.assert_allclose(along, np.array([0.05, -0.3, 0.0]) / np.hypot(0.05, 0.3))
    cross = features.axis(f("crossprod(edge_tangent(box_rim_center),world_y)"))
    np.testing.assert_allclose(cross, [0, 0, 1])
    np.testing.assert_allclose(features.axis(f("-eef_z")), [0, 0, 1])


def test_a_degenerate_derived_axis_keeps_its_last_value_or_says_so():
    features = features_at(ENTRIES, tcp=(0.5, 0.1, 0.3))
    first = features.axis(f("along(eef_tcp,cup_handle_center)"))
    np.testing.assert_allclose(first, [0, 0, -1])
    features.update(arrays_to_pose(np.array([0.5, 0.1, 0.05]), DOWN))  # on the keypoint
    np.testing.assert_allclose(features.axis(f("along(eef_tcp,cup_handle_center)")), first)
    with pytest.raises(ValidationFailedError, match="degenerate"):
        features.axis(f("crossprod(world_x,world_x)"))


def test_unknown_features_are_named_with_the_known_ones():
    features = features_at(ENTRIES)
    with pytest.raises(ValidationFailedError, match=r"'mug_body_center'.*valid: box_rim_center"):
        features.point(f("mug_body_center"))


def test_an_attached_object_moves_rigidly_with_the_tcp_and_stays_where_released():
    features = features_at(ENTRIES, tcp=(0.5, 0.1, 0.06))
    assert features.nearest_object(0.05) == "cup"
    features.attach("cup")
    rim_in_tcp = DOWN.T @ (np.array([0.55, 0.1, 0.1]) - [0.5, 0.1, 0.06])
    turn = rotation_about(np.array([1.0, 0.0, 0.0]), 1.2) @ DOWN
    features.update(arrays_to_pose(np.array([0.6, -0.1, 0.3]), turn))
    np.testing.assert_allclose(
        features.point(f("cup_rim_center")), [0.6, -0.1, 0.3] + turn @ rim_in_tcp, atol=1e-9
    )
    np.testing.assert_allclose(
        features.axis(f("surface_normal(cup_rim_center)")), turn @ DOWN.T @ [0, 0, 1], atol=1e-9
    )
    np.testing.assert_allclose(features.point(f("box_rim_center")), [0.6, -0.2, 0.1])
    assert features.moves_with_robot(f("cup_rim_center"))
    np.testing.assert_allclose(
        features.lever_arm(f("cup_rim_center")), turn @ rim_in_tcp, atol=1e-9
    )
    released = features.point(f("cup_rim_center"))
    features.detach("cup")
    features.update(arrays_to_pose(np.array([0.3, 0.0, 0.4]), DOWN))
    np.testing.assert_allclose(features.point(f("cup_rim_center")), released)
    assert not features.moves_with_robot(f("cup_rim_center"))
    assert features.lever_arm(f("cup_rim_center")) is None


def test_nearest_object_respects_the_radius_and_unknown_objects_are_refused():
    features = features_at(ENTRIES, tcp=(0.5, 0.1, 0.2))
    assert features.nearest_object(0.1) is None
    assert features.nearest_object(0.16) == "cup"
    with pytest.raises(ValidationFailedError, match="unknown object 'mug'; valid: box, cup"):
        features.attach("mug")


def test_detach_all_only_releases_the_given_mode():
    features = features_at(ENTRIES)
    features.attach("cup", "grasp")
    features.attach("box", "carry")
    assert features.detach_all("carry") == ("box",)
    assert features.attached == {"cup": "grasp"}


def test_objects_of_follows_derived_features():
    features = features_at(ENTRIES)
    assert features.objects_of(f("along(cup_rim_center,box_rim_center)")) == ("box", "cup")
    assert features.objects_of(f("-surface_normal(cup_rim_center)")) == ("cup",)
    assert features.objects_of(f("world_z")) == ()


def test_a_reference_that_moves_with_the_robot_is_read_once():
    features = features_at(ENTRIES, tcp=(0.4, 0.0, 0.3))
    tcp_ref = Reference(features, f("eef_tcp"))
    box_ref = Reference(features, f("box_rim_center"))
    features.update(arrays_to_pose(np.array([0.1, 0.2, 0.3]), DOWN))
    assert tcp_ref.frozen and not box_ref.frozen
    np.testing.assert_allclose(tcp_ref.value(features), [0.4, 0.0, 0.3])
    np.testing.assert_allclose(box_ref.value(features), [0.6, -0.2, 0.1])


def test_regrounding_takes_what_changed_and_leaves_held_and_kept_features_alone():
    features = features_at(ENTRIES, tcp=(0.5, 0.1, 0.05))
    features.attach("cup", "grasp")
    features.update(arrays_to_pose(np.array([0.5, 0.1, 0.25]), DOWN))  # carried up 20 cm
    features.detach("cup")
    features.attach("box", "grasp")  # now held: its features follow the gripper
    moved_box = table(box_rim_center=((0.7, -0.2, 0.1), "box"))
    kept_cup = table(
        cup_handle_center=((0.5, 0.1, 0.05), "cup"),  # as before: the re-grounding kept it
        cup_rim_center=((0.65, 0.1, 0.1), "cup"),  # re-observed 10 cm away
    )
    after = {
        **ENTRIES,
        **moved_box,
        **kept_cup,
        **table(**{"surface_normal(cup_rim_center)": ((0.0, 1.0, 0.0), "cup")}),
    }
    moved = features.reground(ENTRIES, after)
    # kept: still where the carry left it, not the stale value of the table
    np.testing.assert_allclose(features.point(f("cup_handle_center")), [0.5, 0.1, 0.25])
    np.testing.assert_allclose(features.point(f("cup_rim_center")), [0.65, 0.1, 0.1])
    np.testing.assert_allclose(features.point(f("box_rim_center")), [0.6, -0.2, 0.1])  # held
    np.testing.assert_allclose(features.axis(f("surface_normal(cup_rim_center)")), [0, 1, 0])
    assert moved == pytest.approx({"cup_rim_center": np.hypot(0.1, 0.2)})
