"""PosWaypoint: waypoint timing, the task frame of vector offsets, its listing line."""

from __future__ import annotations

import numpy as np
import pytest

from common.lib.control.controllers.kind import PlanContext
from common.lib.control.controllers.pos_waypoint import PosWaypoint, PosWaypointController
from tests.common.lib.control.helpers import context, features_at, table

BALL = table(ball_body_center=((0.5, 0.1, 0.03), "ball"))


def test_pos_waypoint_scalar_offsets_run_from_the_start_through_every_waypoint():
    features = features_at(BALL, tcp=(0.4, 0.0, 0.3))
    spec = PosWaypoint(
        control="eef_tcp", reference="ball_body_center", axis="world_z", offsets=[0.2, 0.1]
    )
    controller = PosWaypointController(spec, "1:PosWaypoint", features, duration_s=2.0)
    start = controller.objective(context(features, 0.0))
    np.testing.assert_allclose(start.errors, [0.0], atol=1e-12)
    np.testing.assert_allclose(start.rows, [[0, 0, 1]])
    samples = [controller.profile.sample(t)[0][0] for t in np.linspace(0, 2, 2001)]
    assert min(abs(s - 0.2) for s in samples) < 1e-3  # passes the first waypoint
    end = controller.objective(context(features, 2.0))
    np.testing.assert_allclose(end.errors, [0.1 - 0.27])
    assert not end.done
    np.testing.assert_allclose(controller.waypoints(features)[:, 2], [0.23, 0.13])


def test_pos_waypoint_vector_offsets_live_in_the_task_frame_of_the_axis():
    features = features_at(BALL, tcp=(0.4, 0.0, 0.3))
    spec = PosWaypoint(
        control="eef_tcp",
        reference="ball_body_center",
        axis="-world_x",
        offsets=[(0.1, 0.0, 0.0), (0.0, 0.0, 0.05)],
    )
    controller = PosWaypointController(spec, "1:PosWaypoint", features, duration_s=2.0)
    # task frame of -world_x: x = world_z, z = -world_x
    np.testing.assert_allclose(
        controller.waypoints(features), [[0.5, 0.1, 0.13], [0.45, 0.1, 0.03]], atol=1e-12
    )
    objective = controller.objective(context(features, 1.0))
    np.testing.assert_allclose(objective.rows, np.eye(3))
    assert np.linalg.norm(objective.rates) <= 0.25 + 1e-12


def test_pos_waypoint_lists_scalar_and_vector_offsets():
    spec = PosWaypoint(
        control="eef_tcp", reference="ball_body_center", axis="world_z", offsets=[0.05, (0, 0, 1)]
    )
    assert spec.listing(str) == (
        "PosWaypoint(eef_tcp → ball_body_center, along world_z, "
        "offsets [0.050, (0.000, 0.000, 1.000)] m)"
    )


def test_pos_waypoint_plans_every_waypoint_and_its_path_length():
    features = features_at(BALL, tcp=(0.4, 0.0, 0.3))
    spec = PosWaypoint(
        control="eef_tcp", reference="ball_body_center", axis="world_z", offsets=[0.2, 0.1]
    )
    controller = PosWaypointController(spec, "1", features, duration_s=1.0)
    known = spec.plan(controller, PlanContext(features, True, 0.15, 0.8))
    np.testing.assert_allclose(known.targets[:, 2], [0.23, 0.13])
    assert known.path_m == pytest.approx(abs(0.2 - 0.27) + 0.1)
    np.testing.assert_allclose(known.reached(np.array([0.4, 0.0, 0.3])), [0.4, 0.0, 0.13])
    unknown = spec.plan(controller, PlanContext(features, False, 0.15, 0.8))
    assert unknown.path_m == 0.15
