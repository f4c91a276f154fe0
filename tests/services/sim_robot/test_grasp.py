"""Grasps hold: close on the ball / cube, lift 15 cm, the object stays in the gripper."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.robot import ResetRequest
from tests.services.sim_robot.conftest import move


@pytest.mark.parametrize(
    ("scene", "body", "mass_kg"), [("ball_basket", "ball", 0.3), ("cube_drawer", "cube", None)]
)
def test_grasp_and_lift_15cm_keeps_the_object_in_the_gripper(robot, scene, body, mass_kg):
    robot.reset(ResetRequest(scene=scene, seed=2))
    if mass_kg is not None:  # the heaviest ball the task allows
        robot.model.body_mass[robot.model.body(body).id] = mass_kg
    start = robot.data.body(body).xpos.copy()
    move(robot, start + np.array([0, 0, 0.12]), "open")
    move(robot, start, "open")
    closed = move(robot, start, "close", 0.8)
    assert closed.holding and closed.gripper_width_m > 0.03
    move(robot, start + np.array([0, 0, 0.15]), "close", 1.2)
    lifted = move(robot, start + np.array([0, 0, 0.15]), "close", 1.5)
    obj = robot.data.body(body).xpos
    assert obj[2] - start[2] > 0.14
    assert np.linalg.norm(obj - np.array(lifted.tcp_pose.position)) < 0.01
    assert lifted.holding
    assert lifted.wrench[2] < -0.5  # the F/T sensor feels the object's weight (pulls down)
