"""Shared helpers for the simulated-robot tests (real MuJoCo, real pinocchio)."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.base import Pose
from common.contracts.robot import GripperCommand, RobotCommand, StepRequest
from services.sim_robot.robot_model import HOME_TCP_ROTATION
from services.sim_robot.sim import SimRobot


def tcp_pose(position, rotation=HOME_TCP_ROTATION) -> Pose:
    """A TCP pose (base frame) from a position and a rotation matrix (default: approach down)."""
    matrix = np.eye(4)
    matrix[:3, :3] = rotation
    matrix[:3, 3] = position
    return Pose.from_matrix(matrix)


def hold(robot: SimRobot, command: RobotCommand, seconds: float, dt: float = 0.02):
    """Step ``command`` at 50 Hz for ``seconds``; returns the list of states."""
    return [
        robot.step(StepRequest(command=command, duration_s=dt)) for _ in range(round(seconds / dt))
    ]


def move(
    robot: SimRobot, position, grip: str = "open", seconds: float = 1.0, force_n: float = 20.0
):
    """Command a TCP position (approach down) and hold it; returns the last state."""
    command = RobotCommand(
        tcp_target=tcp_pose(position), gripper=GripperCommand(action=grip, force_n=force_n)
    )
    return hold(robot, command, seconds)[-1]


@pytest.fixture
def robot():
    with SimRobot() as sim:
        yield sim
