"""One program step at run time: termination, gripper timing, attachment (lib.control.step)."""

from __future__ import annotations

import numpy as np

from common.contracts.controllers import GripperControl, PosAlign
from common.contracts.features import parse_feature
from common.contracts.program import ProgramStep
from common.contracts.robot import RobotState, SafetyEnvelope
from common.lib.control.step import StepRun
from common.lib.geometry import arrays_to_pose
from tests.common.lib.control.helpers import DOWN, SETTINGS, features_at, table

ENTRIES = table(
    ball_body_center=((0.5, 0.1, 0.03), "ball"),
    basket_rim_center=((0.6, -0.2, 0.1), "basket"),
)
AT_BALL = PosAlign(control="eef_tcp", reference="ball_body_center", offset=(0.0, 0.0, 0.0))


def robot_state(tcp, time_s=0.0, holding=False, width=0.085) -> RobotState:
    return RobotState(
        time_s=time_s,
        joint_positions=[0.0] * 6,
        joint_velocities=[0.0] * 6,
        tcp_pose=arrays_to_pose(np.asarray(tcp, dtype=float), DOWN),
        gripper_width_m=width,
        holding=holding,
    )


def step(*controllers, duration_s=1.0, timeout_s=2.0) -> ProgramStep:
    return ProgramStep(
        name="s",
        controllers=list(controllers),
        duration_s=duration_s,
        timeout_s=timeout_s,
        max_speed_mps=0.2,
    )


def run_ticks(run: StepRun, states, dt=0.02):
    ticks = []
    for i, state in enumerate(states):
        run.features.update(state.tcp_pose)
        ticks.append(run.tick(state, i * dt, dt))
    return ticks


def test_a_step_converges_only_after_settle_ticks_within_tolerance():
    features = features_at(ENTRIES, tcp=(0.5, 0.1, 0.032))
    run = StepRun(step(AT_BALL), features, SETTINGS, SafetyEnvelope(), "open")
    ticks = run_ticks(run, [robot_state((0.5, 0.1, 0.032))] * SETTINGS.settle_ticks)
    assert [t.status for t in ticks] == ["running"] * (SETTINGS.settle_ticks - 1) + ["converged"]
    assert run.final_errors() == {"1:PosAlign": 0.002}


def test_a_step_that_cannot_converge_times_out():
    features = features_at(ENTRIES, tcp=(0.5, 0.1, 0.3))
    run = StepRun(
        step(AT_BALL, duration_s=0.1, timeout_s=0.1), features, SETTINGS, SafetyEnvelope(), "open"
    )
    ticks = run_ticks(run, [robot_state((0.5, 0.1, 0.3))] * 7)
    assert ticks[4].status == "running" and ticks[5].status == "timeout"  # 0.1 s at 0.02 s


def test_closing_on_an_object_attaches_it_and_opening_releases_it():
    features = features_at(ENTRIES, tcp=(0.5, 0.1, 0.03))
    grasp = step(AT_BALL, GripperControl(state="close", time=1.0))
    run = StepRun(grasp, features, SETTINGS, SafetyEnvelope(), "open")
    states = [robot_state((0.5, 0.1, 0.03), holding=i > 5, width=0.05) for i in range(40)]
    ticks = run_ticks(run, states)
    first_close = next(i for i, t in enumerate(ticks) if t.command.gripper == "close")
    assert first_close == SETTINGS.settle_ticks - 1  # others converged for settle_ticks ticks
    assert ticks[-1].status == "converged"
    assert features.attached == {"ball": "grasp"}
    run.finish()
    features.update(arrays_to_pose(np.array([0.6, -0.2, 0.2]), DOWN))
    np.testing.assert_allclose(features.point(parse_feature("ball_body_center")), [0.6, -0.2, 0.2])

    release = StepRun(
        step(GripperControl(state="open", time=0.0)), features, SETTINGS, SafetyEnvelope(), "close"
    )
    run_ticks(release, [robot_state((0.6, -0.2, 0.2))])
    assert features.attached == {}
    features.update(arrays_to_pose(np.array([0.3, 0.0, 0.4]), DOWN))
    np.testing.assert_allclose(features.point(parse_feature("ball_body_center")), [0.6, -0.2, 0.2])


def test_controlling_an_object_nobody_holds_carries_it_for_the_step_only():
    features = features_at(ENTRIES, tcp=(0.5, 0.1, 0.1))
    push = PosAlign(control="ball_body_center", reference="basket_rim_center", axis="world_x")
    run = StepRun(step(push), features, SETTINGS, SafetyEnvelope(), "open")
    assert features.attached == {"ball": "carry"}
    run_ticks(run, [robot_state((0.55, 0.1, 0.1))])
    np.testing.assert_allclose(features.point(parse_feature("ball_body_center")), [0.55, 0.1, 0.03])
    run.finish()
    assert features.attached == {}
    features.update(arrays_to_pose(np.array([0.3, 0.0, 0.4]), DOWN))
    np.testing.assert_allclose(features.point(parse_feature("ball_body_center")), [0.55, 0.1, 0.03])


def test_the_composed_twist_never_exceeds_the_step_speed():
    features = features_at(ENTRIES, tcp=(0.3, 0.3, 0.4))
    rows = [
        PosAlign(control="eef_tcp", reference="ball_body_center", axis=axis)
        for axis in ("world_x", "world_y", "world_z")
    ]
    run = StepRun(step(*rows), features, SETTINGS, SafetyEnvelope(), "open")
    tick = run_ticks(run, [robot_state((0.3, 0.3, 0.4))])[0]
    assert all(abs(o.rates[0]) == 0.2 for o in tick.objectives)  # each row saturates …
    assert np.linalg.norm(tick.command.linear_mps) <= 0.2 + 1e-12  # … but not their sum
    direction = np.array([0.2, -0.2, -0.2]) / np.linalg.norm([0.2, 0.2, 0.2])
    np.testing.assert_allclose(tick.command.linear_mps, 0.2 * direction)
