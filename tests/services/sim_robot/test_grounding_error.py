"""The evaluator's grounding error: measured features against the truth, matched by name or
by type, robot-state and fixed features skipped."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.grounding import Evidence, GroundedAxis, GroundedKeypoint, Grounding
from services.sim_robot.grounding_error import axis_type, grounding_errors, keypoint_type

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


def test_a_feature_without_a_truth_of_its_type_is_not_scored():
    grounding = Grounding(keypoints={"mug_handle_center": keypoint([0.3, 0.3, 0.1])})
    assert grounding_errors(grounding, TRUE_KEYPOINTS, TRUE_AXES) == {}
