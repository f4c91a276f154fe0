"""The low-level controller: impedance step, force control while sliding in every direction,
the F/T reading, the envelope."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from common.contracts.robot import (
    GripperCommand,
    ResetRequest,
    RobotCommand,
    SafetyEnvelope,
    StepRequest,
)
from services.sim_robot.robot_model import HOME_TCP_POSITION_M, HOME_TCP_ROTATION
from services.sim_robot.scenes import parts
from tests.services.sim_robot.conftest import hold, tcp_pose


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.linalg.norm(pin.log3(a.T @ b))))


def test_a_10cm_cartesian_step_settles_within_5mm_and_2deg_in_1_5s(robot):
    robot.reset(ResetRequest(scene="ball_basket", seed=0))
    goal = HOME_TCP_POSITION_M + np.array([0.1, 0.0, 0.0])
    fast = SafetyEnvelope(max_speed_mps=2.0)
    command = RobotCommand(tcp_target=tcp_pose(goal), envelope=fast)
    states = hold(robot, command, 1.5)
    final = states[-1]
    position_error = np.linalg.norm(np.array(final.tcp_pose.position) - goal)
    assert position_error < 0.005
    assert _angle_deg(final.tcp_pose.rotation(), HOME_TCP_ROTATION) < 2.0
    assert abs(final.time_s - 1.5) < 1e-9  # exactly 75 × 20 ms of simulated time
    # it did move: halfway through the step the TCP was already well away from home
    assert np.linalg.norm(np.array(states[10].tcp_pose.position) - HOME_TCP_POSITION_M) > 0.03


SLIDES = {
    "+x": (1.0, 0.0, 0.0),
    "-x": (-1.0, 0.0, 0.0),
    "+y": (0.0, 1.0, 0.0),
    "-y": (0.0, -1.0, 0.0),
    "diagonal": (0.7071, 0.7071, 0.0),
}


@pytest.mark.parametrize("direction", list(SLIDES.values()), ids=list(SLIDES))
def test_pressing_down_holds_5n_while_sliding_10cm_with_the_fingertips_on_the_table(
    robot, direction
):
    """5 N ± 1 N on the F/T sensor (10 ms filter) at every 2 ms sample while the set-point
    slides 10 cm at 5 cm/s, and the fingertips never leave the table (raw contact force > 0
    at every physics step)."""
    robot.reset(ResetRequest(scene="ball_basket", seed=0))
    direction = np.array(direction)
    start = np.array([0.42, 0.0, 0.02]) - 0.05 * direction  # centred on (0.42, 0), clear of
    closed = GripperCommand(action="close", force_n=20.0)  # the ball and basket
    hold(
        robot,
        RobotCommand(tcp_target=tcp_pose(start + np.array([0, 0, 0.05])), gripper=closed),
        1.0,
    )
    press = {"force_directions": [(0.0, 0.0, -1.0)], "force_n": [5.0], "gripper": closed}
    hold(robot, RobotCommand(tcp_target=tcp_pose(start), **press), 1.5)  # make contact
    fingertips = parts.body_geoms(robot.model, "finger_left") | parts.body_geoms(
        robot.model, "finger_right"
    )
    table = {robot.model.geom("table_top").id}
    forces, contact = [], []
    dt = robot.model.opt.timestep
    for k in range(1000):  # 2 s, one physics step per request, the target 0.1 mm further each
        target = start + direction * 0.05 * dt * (k + 1)
        state = robot.step(
            StepRequest(command=RobotCommand(tcp_target=tcp_pose(target), **press), duration_s=dt)
        )
        forces.append(state.wrench[2])
        contact.append(parts.contact_force(robot.model, robot.data, fingertips, table))
    forces, contact = np.array(forces), np.array(contact)
    assert np.all(np.abs(forces - 5.0) <= 1.0), f"F/T {forces.min():.2f}..{forces.max():.2f} N"
    assert contact.min() > 0.5, f"fingertip contact force down to {contact.min():.2f} N"
    travel = (np.array(state.tcp_pose.position) - start) @ direction
    assert travel > 0.09  # it really slid
    assert abs(state.tcp_pose.position[2] - 0.015) < 0.002  # fingertips (15 mm below) on it


def test_wrench_reads_zero_in_free_space_with_the_tool_weight_removed(robot):
    robot.reset(ResetRequest(scene="iron_tie", seed=1))  # an iron mounted in the gripper
    state = hold(
        robot,
        RobotCommand(
            tcp_target=tcp_pose(HOME_TCP_POSITION_M), gripper=GripperCommand(action="close")
        ),
        0.5,
    )[-1]
    assert np.linalg.norm(state.wrench[:3]) < 0.05
    assert np.linalg.norm(state.wrench[3:]) < 0.01
    assert state.holding


def test_envelope_clamps_workspace_speed_and_force_and_reports_them(robot):
    robot.reset(ResetRequest(scene="ball_basket", seed=0))
    envelope = SafetyEnvelope(max_speed_mps=0.2, max_force_n=10.0, max_grip_force_n=30.0)
    far = tcp_pose([1.5, 0.0, 0.4])  # beyond the workspace box (x ≤ 0.9)
    command = RobotCommand(
        tcp_target=far,
        envelope=envelope,
        force_directions=[(0, 0, -1.0)],
        force_n=[25.0],
        gripper=GripperCommand(action="close", force_n=50),
    )
    state = robot.step(StepRequest(command=command, duration_s=0.1))
    text = " | ".join(state.violations)
    assert "workspace x 1.500 > 0.900 m" in text
    assert "speed" in text and "> 0.20 m/s" in text
    assert "force 25.0 > 10.0 N" in text
    assert "grip force 50.0 > 30.0 N" in text
    # the set-point moved no faster than 0.2 m/s: after 0.6 s the TCP advanced ≤ 12.5 cm in x
    state = hold(robot, command, 0.5)[-1]
    advance = state.tcp_pose.position[0] - HOME_TCP_POSITION_M[0]
    assert 0.05 < advance < 0.125
    # violations are reported per state, then drained
    quiet = RobotCommand(tcp_target=tcp_pose(state.tcp_pose.position))
    hold(robot, quiet, 0.3)
    assert robot.step(StepRequest(command=quiet, duration_s=0.02)).violations == []
