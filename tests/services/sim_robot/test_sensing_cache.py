"""A still world is rendered once per burst; the frames still differ by their sensor noise,
and the world moving renders again."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.robot import ResetRequest
from services.sim_robot.robot_model import HOME_TCP_POSITION_M
from services.sim_robot.sim import SimRobot
from tests.services.sim_robot.conftest import move


@pytest.fixture(scope="module")
def robot():
    with SimRobot() as sim:
        yield sim


def test_a_burst_of_a_still_world_renders_once_and_draws_noise_per_frame(robot):
    robot.reset(ResetRequest(scene="ball_basket", seed=3, condition="realistic"))
    first, second = robot.observe(), robot.observe()
    assert robot._rendered is not None and not robot._rendered[1][0].flags.writeable
    assert not np.array_equal(first.depth_m, second.depth_m)  # each frame its own noise


def test_the_ideal_frames_of_a_still_world_are_equal_and_not_shared(robot):
    robot.reset(ResetRequest(scene="ball_basket", seed=3, condition="ideal"))
    first, second = robot.observe(), robot.observe()
    assert np.array_equal(first.rgb, second.rgb) and first.rgb is not second.rgb
    first.depth_m[0, 0] = -1.0  # an observation is the caller's to edit
    assert robot.observe().depth_m[0, 0] != -1.0


def test_the_world_moving_renders_again(robot):
    robot.reset(ResetRequest(scene="ball_basket", seed=3, condition="ideal"))
    before = robot.observe()
    move(robot, np.add(HOME_TCP_POSITION_M, (0.0, 0.0, 0.1)), seconds=0.5)
    after = robot.observe()
    assert not np.array_equal(before.rgb, after.rgb)
