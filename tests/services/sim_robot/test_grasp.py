"""Grasps hold: close on the ball / cube, lift 15 cm, the object stays in the gripper; an
opening to a width lets go and stops there."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.robot import GripperCommand, ResetRequest, RobotCommand
from tests.services.sim_robot.conftest import hold, move, tcp_pose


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


def test_an_opening_to_a_width_lets_go_and_stops_the_fingers_there(robot):
    """Holding the cube, the gripper opens to 1 cm more than its width: the cube is let go
    (it stays on the table as the hand rises) and the fingers stop within a millimetre of
    the width asked, where a full opening goes to the stroke's end."""
    robot.reset(ResetRequest(scene="cube_drawer", seed=2))
    start = robot.data.body("cube").xpos.copy()
    move(robot, start + np.array([0, 0, 0.12]), "open")
    move(robot, start, "open")
    held = move(robot, start, "close", 0.8)
    assert held.holding
    width = held.gripper_width_m + 0.01
    command = RobotCommand(
        tcp_target=tcp_pose(start), gripper=GripperCommand(action="open", width_m=width)
    )
    widths = [state.gripper_width_m for state in hold(robot, command, 0.6)]
    assert abs(widths[-1] - width) < 0.001 and max(widths) < width + 0.002
    risen = move(robot, start + np.array([0, 0, 0.1]), "open", 1.0)
    assert not risen.holding and robot.data.body("cube").xpos[2] < start[2] + 0.005
    assert risen.gripper_width_m > width + 0.02  # a full opening
