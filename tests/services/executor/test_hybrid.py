"""Hybrid force + motion on the simulated robot: ForceConstant(-z, 5 N) + PosDMPSpiral."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.robot import ResetRequest
from common.lib.control.demos import demo
from common.runtime.settings import ExecutorSettings
from services.executor.runner import ProgramRunner
from services.sim_robot.sim import SimRobot
from tests.services.executor.hybrid import (
    FORCE_N,
    RADIUS_M,
    SPIRAL_STEP,
    TABLE_SPOT,
    hybrid_program,
)

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def spiral_samples():
    """Every tick's sample of the spiral step (one rollout shared by the tests below)."""
    samples = []
    with SimRobot() as robot:
        state = robot.reset(ResetRequest(scene="ball_basket", seed=0)).robot_state
        runner = ProgramRunner(robot, ExecutorSettings(telemetry_every=1), telemetry=samples.append)
        execution = runner.run(hybrid_program(), state)
    assert execution.status == "completed", execution.reason
    return [s for s in samples if s.step_index == SPIRAL_STEP]


def _in_plane(samples) -> np.ndarray:
    return np.array([s.tcp_position for s in samples])[:, :2] - np.array(TABLE_SPOT[:2])


def test_the_spiral_is_traced_within_5mm_while_in_force_control(spiral_samples):
    commanded = np.array([s.force_commanded for s in spiral_samples])
    np.testing.assert_allclose(commanded, np.tile([0.0, 0.0, -FORCE_N], (len(commanded), 1)))
    tracking = np.array([s.errors["trace_spiral/2:PosDMPSpiral"] for s in spiral_samples])
    assert tracking.max() < 0.005, f"tracking error up to {tracking.max() * 1e3:.1f} mm"
    path = _in_plane(spiral_samples)
    ideal = demo("spiral") * RADIUS_M
    distance = np.min(np.linalg.norm(path[:, None, :] - ideal[None, :, :], axis=2), axis=1)
    assert distance.max() < 0.005, f"off the spiral by up to {distance.max() * 1e3:.1f} mm"
    assert np.linalg.norm(path[-1]) == pytest.approx(RADIUS_M, abs=0.003)  # reached the rim
    push = np.array([s.force_measured[2] for s in spiral_samples])  # table pushes back: +z
    assert abs(np.median(push) - FORCE_N) < 1.0


def test_the_table_force_stays_at_5_n_plus_minus_1_n_while_tracing(spiral_samples):
    push = np.array([s.force_measured[2] for s in spiral_samples])
    assert np.all(np.abs(push - FORCE_N) <= 1.0), f"force {push.min():.1f}..{push.max():.1f} N"
