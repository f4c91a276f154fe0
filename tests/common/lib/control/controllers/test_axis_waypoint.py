"""AxisWaypoint: unwrapped angles beyond a half turn, its plan facts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from common.lib.control.controllers.axis_waypoint import AxisWaypoint, AxisWaypointController
from common.lib.control.controllers.kind import PlanContext
from common.lib.geometry import arrays_to_pose, rotation_about
from tests.common.lib.control.helpers import DOWN, context, features_at


def test_axis_waypoint_follows_angles_beyond_a_half_turn():
    features = features_at({}, rotation=DOWN)
    spec = AxisWaypoint(control="eef_x", reference="world_x", about="world_z", angles=[2 * math.pi])
    controller = AxisWaypointController(spec, "1:AxisWaypoint", features, duration_s=6.0)
    rotation, dt = DOWN.copy(), 0.01
    for tick in range(700):
        objective = controller.objective(context(features, tick * dt, duration_s=6.0))
        assert abs(objective.rates[0]) <= 2.0
        rotation = rotation_about(np.array([0, 0, 1.0]), float(objective.rates[0]) * dt) @ rotation
        features.update(arrays_to_pose(np.zeros(3), rotation))
    final = controller.objective(context(features, 7.0, duration_s=6.0))
    assert final.done
    assert controller._unwrapped == pytest.approx(2 * math.pi, abs=0.03)


def test_axis_waypoint_lists_degrees_and_plans_its_whole_turn():
    features = features_at({}, rotation=DOWN)
    spec = AxisWaypoint(control="eef_x", reference="world_x", about="world_z", angles=[math.pi, 0])
    assert spec.listing(str) == (
        "AxisWaypoint(eef_x → world_x, about world_z, angles [180.0°, 0.0°])"
    )
    controller = AxisWaypointController(spec, "1", features, duration_s=1.0)
    hint = spec.plan(controller, PlanContext(features, True, 0.15, 0.8))
    assert hint.turn_rad == pytest.approx(2 * math.pi)
