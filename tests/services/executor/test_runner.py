"""ProgramRunner on the real simulated robot: lockstep loop, telemetry, limits, safe stops."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.controllers import ForceConstant, PosAlign, PosWaypoint
from common.contracts.errors import ConflictError, PeerUnavailableError
from common.contracts.program import Program, ProgramStep
from common.contracts.robot import ResetRequest, StepRequest
from common.runtime.settings import ExecutorSettings
from services.executor.runner import ProgramRunner
from services.sim_robot.sim import SimRobot
from tests.services.executor.sim_support import (
    compile_fixture,
    load_fixture,
)
from tests.support.sim_truth import truth_grounding

SETTINGS = ExecutorSettings()


@pytest.fixture
def ball_scene():
    """The ball_basket scene and the first four steps of its fixture (grasp and lift)."""
    with SimRobot() as robot:
        state = robot.reset(ResetRequest(scene="ball_basket", seed=0)).robot_state
        program = compile_fixture(load_fixture("ball_basket"), robot.scene, state)
        yield robot, state, program.model_copy(update={"steps": program.steps[:4]})


def with_step(program: Program, step: ProgramStep) -> Program:
    return program.model_copy(update={"steps": [*program.steps, step]})


def step(name: str, *controllers, duration_s=1.0, timeout_s=6.0) -> ProgramStep:
    return ProgramStep(
        name=name,
        controllers=list(controllers),
        duration_s=duration_s,
        timeout_s=timeout_s,
        max_speed_mps=0.15,
    )


def test_lockstep_ticks_telemetry_speed_limit_and_held_directions(ball_scene):
    robot, state, program = ball_scene
    samples = []
    execution = ProgramRunner(robot, SETTINGS, telemetry=samples.append).run(program, state)
    assert execution.status == "completed", execution.reason
    assert [s.status for s in execution.steps] == ["converged"] * 4
    assert execution.sim_time_s == pytest.approx(execution.ticks / SETTINGS.rate_hz, abs=1e-6)
    assert len(samples) == pytest.approx(execution.ticks / SETTINGS.telemetry_every, abs=4)
    assert robot.state().holding  # the ball is in the gripper after the lift
    positions = np.array([s.tcp_position for s in samples])
    times = np.array([s.time_s for s in samples])
    speeds = np.linalg.norm(np.diff(positions, axis=0), axis=1) / np.diff(times)
    assert speeds.max() <= 0.15 * 1.1  # the steps' max_speed_mps (default 0.15 m/s)
    lift = positions[np.array([s.step_index for s in samples]) == 3]
    assert np.ptp(lift[:, 0]) < 0.003 and np.ptp(lift[:, 1]) < 0.003  # only z was claimed
    assert lift[-1, 2] - lift[0, 2] > 0.1
    assert "lift_ball/1:PosAlign" in samples[-1].errors


def test_a_second_program_is_refused_while_one_runs_on_the_robot(ball_scene):
    robot, state, program = ball_scene
    refusals = []
    runner = ProgramRunner(robot, SETTINGS)

    def try_again(_sample) -> None:
        if not refusals:
            try:
                runner.run(program, state)
            except ConflictError as exc:
                refusals.append(exc)

    runner.telemetry = try_again
    assert runner.run(program, state).status == "completed"
    assert len(refusals) == 1 and "already running a program" in str(refusals[0])


def test_leaving_the_workspace_stops_safely_holding_pose_and_gripper(ball_scene):
    robot, state, program = ball_scene
    runner = ProgramRunner(robot, SETTINGS)
    assert runner.run(program, state).status == "completed"  # the ball is lifted
    low_roof = program.envelope.model_copy(update={"workspace_max_m": (0.9, 0.6, 0.3)})
    too_high = step(
        "too_high", PosAlign(control="eef_tcp", reference="eef_tcp", axis="world_z", offset=0.3)
    )
    program = program.model_copy(update={"steps": [too_high], "envelope": low_roof})
    execution = runner.run(program, robot.state())
    assert execution.status == "aborted"
    assert "set-point z = 0.30" in execution.reason and "[-0.020, 0.300] m" in execution.reason
    assert execution.steps[0].status == "aborted"
    final = robot.state()
    assert final.holding  # open nothing
    assert final.tcp_pose.position[2] < 0.3
    assert np.linalg.norm(final.tcp_twist[:3]) < 0.05  # held still


class FlakyRobot:
    """A real simulated robot whose link drops after ``steps`` steps (fault injection)."""

    def __init__(self, robot: SimRobot, steps: int) -> None:
        self.robot, self.left = robot, steps
        self.robot_id = robot.robot_id

    def step(self, request: StepRequest):
        self.left -= 1
        if self.left < 0:
            raise PeerUnavailableError(f"robot {self.robot_id} did not answer in 5.0 s")
        return self.robot.step(request)

    def observe(self):
        return self.robot.observe()


def test_a_lost_robot_aborts_the_run_and_skips_the_rest(ball_scene):
    robot, state, program = ball_scene
    execution = ProgramRunner(FlakyRobot(robot, steps=30), SETTINGS).run(program, state)
    assert execution.status == "aborted"
    assert execution.reason.startswith("robot error: robot sim0 did not answer")
    assert execution.ticks == 30
    assert [s.status for s in execution.steps][-2:] == ["skipped", "skipped"]


def test_a_step_that_times_out_fails_the_run(ball_scene):
    robot, state, program = ball_scene
    in_the_air = step(
        "press_on_nothing",
        ForceConstant(axis="-world_z", force=5.0),
        duration_s=0.2,
        timeout_s=0.5,
    )
    program = program.model_copy(update={"steps": [in_the_air, *program.steps[:1]]})
    execution = ProgramRunner(robot, SETTINGS).run(program, state)
    assert execution.status == "failed"
    assert execution.reason == "step 1 press_on_nothing timed out"
    assert execution.steps[0].status == "timeout"
    assert execution.steps[0].duration_s == pytest.approx(0.5, abs=0.021)
    assert execution.steps[0].final_errors["1:ForceConstant"] == pytest.approx(5.0, abs=0.5)
    assert execution.steps[1].status == "skipped"


def test_real_time_mode_runs_the_loop_on_the_wall_clock(ball_scene):
    robot, state, program = ball_scene
    short = program.model_copy(update={"steps": program.steps[2:3]})  # close the gripper
    execution = ProgramRunner(robot, SETTINGS, realtime=True).run(short, state)
    assert execution.status == "completed"
    assert execution.wall_time_s >= 0.9 * execution.sim_time_s


def test_a_tool_in_hand_is_attached_from_the_start():
    with SimRobot() as robot:
        state = robot.reset(ResetRequest(scene="erase_scribble", seed=1)).robot_state
        assert state.holding
        grounding = truth_grounding(robot.scene, state)
        program = compile_fixture(load_fixture("erase_scribble"), robot.scene, state)
        normal = "surface_normal(red_scribble_surface_center)"
        steps = [
            step(
                "sideways",
                PosAlign(control="eef_tcp", reference="eef_tcp", axis="world_y", offset=0.06),
            ),
            step(
                "over_scribble",
                PosWaypoint(
                    control="eraser_bottom_center",
                    reference="red_scribble_surface_center",
                    axis=normal,
                    offsets=[(0.0, 0.0, 0.05)],
                ),
                duration_s=2.0,
            ),
        ]
        program = program.model_copy(update={"steps": steps})
        execution = ProgramRunner(robot, SETTINGS).run(program, state)
        eraser = robot.scene.ground_truth_keypoints()["eraser_bottom_center"]
    assert execution.status == "completed", execution.reason
    target = np.array(grounding.keypoints["red_scribble_surface_center"].position)
    target = target + 0.05 * np.array(grounding.axes[normal].vector)
    assert np.linalg.norm(eraser - target) < 0.006
