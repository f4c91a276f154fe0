"""Lockstep determinism: same scene, seed and commands → identical states, bit for bit."""

from __future__ import annotations

import numpy as np

from common.contracts.robot import GripperCommand, ResetRequest, RobotCommand, StepRequest
from services.sim_robot.sim import SimRobot
from tests.services.sim_robot.conftest import tcp_pose


def _episode(scene: str, seed: int) -> list:
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene=scene, seed=seed))
        ball = robot.data.body("ball").xpos.copy() if scene == "ball_basket" else None
        target = ball if ball is not None else np.array([0.5, 0.0, 0.1])
        states = []
        for k in range(40):
            grip = "close" if k > 25 else "open"
            command = RobotCommand(
                tcp_target=tcp_pose(target + np.array([0, 0, 0.1 * (k < 20)])),
                gripper=GripperCommand(action=grip),
                force_directions=[(0, 0, -1.0)] if k > 30 else [],
                force_n=[2.0] if k > 30 else [],
            )
            states.append(robot.step(StepRequest(command=command, duration_s=0.05)))
        return [s.model_dump() for s in states] + [robot.data.qpos.tobytes()]


def test_same_seed_and_commands_give_identical_states_bit_for_bit():
    first = _episode("ball_basket", 7)
    second = _episode("ball_basket", 7)
    assert first == second
    assert _episode("ball_basket", 8)[-1] != first[-1]  # another seed is another world
