"""Contact quality: friction below and above the Coulomb limit, a tool gliding under force,
grasps that hold still on faces met at an angle."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.robot import GripperCommand, ResetRequest, RobotCommand, StepRequest
from services.sim_robot.scenes import parts
from services.sim_robot.world import FINGERTIP_TABLE_FRICTION
from tests.services.sim_robot.conftest import hold, move, tcp_pose

CLOSED = GripperCommand(action="close", force_n=20.0)
PRESS_N = 5.0


def _up(height_m: float) -> np.ndarray:
    return np.array([0.0, 0.0, height_m])


def _press_on_the_table(robot, spot=(0.42, 0.0)) -> np.ndarray:
    start = np.array([*spot, 0.02])
    hold(robot, RobotCommand(tcp_target=tcp_pose(start + _up(0.05)), gripper=CLOSED), 1.0)
    press = RobotCommand(
        tcp_target=tcp_pose(start),
        force_directions=[(0.0, 0.0, -1.0)],
        force_n=[PRESS_N],
        gripper=CLOSED,
    )
    hold(robot, press, 1.5)
    return start


def _push_sideways(robot, start: np.ndarray, push_n: float) -> list:
    """Press down and push along +x with ``push_n`` (force-controlled, no x stiffness)."""
    command = RobotCommand(
        tcp_target=tcp_pose(start),
        force_directions=[(0.0, 0.0, -1.0), (1.0, 0.0, 0.0)],
        force_n=[PRESS_N, push_n],
        gripper=CLOSED,
    )
    return hold(robot, command, 1.0)


def test_the_fingertips_stick_below_the_friction_limit_and_slide_above_it(robot):
    robot.reset(ResetRequest(scene="ball_basket", seed=0))
    limit_n = FINGERTIP_TABLE_FRICTION * PRESS_N  # 2.5 N
    start = _press_on_the_table(robot)
    held = _push_sideways(robot, start, 0.6 * limit_n)
    xs = np.array([s.tcp_pose.position[0] for s in held])
    creep = (xs[-1] - xs[len(xs) // 2]) / 0.5
    assert abs(creep) < 0.002, f"creeps at {creep * 1e3:.2f} mm/s under 60% of the limit"
    assert held[-1].wrench[0] == pytest.approx(-0.6 * limit_n, abs=0.1)  # the table holds it
    slid = _push_sideways(robot, np.array(held[-1].tcp_pose.position), 1.4 * limit_n)
    xs = np.array([s.tcp_pose.position[0] for s in slid])
    assert (xs[-1] - xs[len(xs) // 2]) / 0.5 > 0.02  # it slides
    # sliding friction is the Coulomb limit, and the press holds meanwhile
    assert -slid[-1].wrench[0] == pytest.approx(limit_n, abs=0.25)
    assert slid[-1].wrench[2] == pytest.approx(PRESS_N, abs=0.5)


def test_the_iron_glides_along_the_tie_pressing_8n(robot):
    robot.reset(ResetRequest(scene="iron_tie", seed=0))
    scene = robot.scene
    points = scene.ground_truth_keypoints()
    right, left = points["tie_right_end"], points["tie_left_end"]
    along = (left - right) / np.linalg.norm(left - right)
    tcp_over_sole = np.array(robot.state().tcp_pose.position) - points["iron_sole_center"]
    start = right + 0.04 * along + tcp_over_sole
    hold(robot, RobotCommand(tcp_target=tcp_pose(start + _up(0.05)), gripper=CLOSED), 2.0)
    press = {"force_directions": [(0.0, 0.0, -1.0)], "force_n": [8.0], "gripper": CLOSED}
    hold(robot, RobotCommand(tcp_target=tcp_pose(start), **press), 1.5)
    length = float(np.linalg.norm(left - right)) - 0.08
    dt = robot.model.opt.timestep
    forces, contact = [], []
    for k in range(round(length / 0.05 / dt)):  # 5 cm/s, one physics step per request
        target = start + along * 0.05 * dt * (k + 1)
        state = robot.step(
            StepRequest(command=RobotCommand(tcp_target=tcp_pose(target), **press), duration_s=dt)
        )
        forces.append(state.wrench[2])
        contact.append(scene.face_force())
    forces, contact = np.array(forces), np.array(contact)
    # the sole's start (static to sliding friction) dips the press by up to ~1.7 N for a few
    # tens of ms; while it glides it stays within ±0.3 N
    assert np.all(np.abs(forces - 8.0) <= 2.0), f"F/T {forces.min():.2f}..{forces.max():.2f} N"
    gliding = forces[round(0.5 / dt) :]
    assert np.all(np.abs(gliding - 8.0) <= 0.5), f"{gliding.min():.2f}..{gliding.max():.2f} N"
    closed = float(np.mean(contact > 0.5))
    assert closed > 0.995, f"the sole touched the tie in {closed:.1%} of the physics steps"
    evaluation = robot.evaluate()
    assert evaluation.success, evaluation.metrics


def test_a_grip_on_hex_corners_holds_still(robot):
    """Closing on the nut's corners (a face met at an angle) must not chatter."""
    robot.reset(ResetRequest(scene="unscrew_nut", seed=0))
    top = robot.scene.ground_truth_keypoints()["black_nut_top_center"]
    grip = top + np.array([0.0, 0.0, -0.002])
    move(robot, grip + _up(0.08), "open", 1.5)
    move(robot, grip, "open", 1.0)
    states = hold(robot, RobotCommand(tcp_target=tcp_pose(grip), gripper=CLOSED), 1.5)
    widths = np.array([s.gripper_width_m for s in states[-40:]])  # the last 0.8 s
    assert np.ptp(widths) < 1e-4, f"jaw width ripple {np.ptp(widths) * 1e3:.2f} mm"
    assert all(s.holding for s in states[-40:])
    assert 0.025 < widths.mean() < 0.04  # across the nut (flats 32 mm, corners 37 mm)


def test_fingertips_do_not_touch_a_grasped_ball_only_the_grip_faces_do(robot):
    robot.reset(ResetRequest(scene="ball_basket", seed=2))
    ball = robot.data.body("ball").xpos.copy()
    move(robot, ball + _up(0.12), "open")
    move(robot, ball + _up(0.005), "open")
    states = hold(robot, RobotCommand(tcp_target=tcp_pose(ball + _up(0.005)), gripper=CLOSED), 1.0)
    model = robot.model
    tips = {model.geom(n).id for n in ("finger_left_tip", "finger_right_tip")}
    pads = {model.geom(n).id for n in ("finger_left_pad", "finger_right_pad")}
    ball_geoms = parts.body_geoms(model, "ball")
    assert parts.touching(robot.data, pads, ball_geoms)
    assert not parts.touching(robot.data, tips, ball_geoms)
    assert states[-1].holding
