"""Run a :class:`~common.contracts.program.Program` on a robot, step by step, tick by tick.

:class:`ProgramRunner` knows only :class:`common.runtime.robot_interface.Robot` and knows no Zenoh.
Every tick of ``1/rate_hz`` s it evaluates the active step's controllers
(:class:`common.lib.control.step.StepRun`), composes them, integrates the impedance set-point
(:mod:`services.executor.setpoint`) and sends one :class:`StepRequest` of ``1/rate_hz`` s.
It interprets a typed program; it never evaluates code.

* **Modes.** Lockstep (default): as fast as the robot steps. ``realtime=True``: each tick
  waits for its wall-clock slot, so the loop runs at ``rate_hz`` in wall time.
* **One program per robot at a time.** A runner serves one robot; a second :meth:`run` while
  one is in progress raises :class:`~common.contracts.errors.ConflictError`.
* **Safe stop** — hold the measured pose, gripper unchanged (open nothing), no force control,
  commanded for ``safe_stop_s`` — on an envelope violation (the set-point leaves the workspace
  box, the measured force exceeds ``max_force_n``, or the robot reports a clamped limit), on a
  robot error (a lost robot), and on a step timeout. Later steps are ``skipped``.
* **Telemetry.** Every ``telemetry_every`` ticks the callback gets a :class:`TelemetrySample`;
  a failing callback is logged and never stops the run.
* **Tools in hand.** If the robot reports ``holding`` at the start, the object with a keypoint
  nearest the TCP (within ``tool_attach_radius_m``) is attached from the first step on.
* **Re-grounding.** With a :class:`Regrounder` set, each subtask boundary whose rest reads a
  feature asks it for the rest recompiled from a new observation; the features it moved are
  taken (held objects' keep following the gripper), and a re-grounding that says the rest
  cannot run ends the run as ``aborted``. The subtasks next in line whose goal the
  re-observation shows already holds (``Regrounding.goals_met``) are ``skipped``.

The result is an :class:`~common.contracts.outcome.Execution` with one outcome per step.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from common.contracts.errors import ConflictError, Gta2Error
from common.contracts.outcome import Execution, Regrounding, StepOutcome
from common.contracts.program import Program, ProgramStep
from common.contracts.robot import RobotState, SafetyEnvelope, StepRequest
from common.lib.control.features import FeatureState
from common.lib.control.objective import GripperAction
from common.lib.control.step import StepRun, StepTick
from common.lib.geometry import vector_norm
from common.runtime.robot_interface import Robot
from common.runtime.settings import ExecutorSettings
from services.executor.setpoint import SetPoint, hold_command

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class TelemetrySample:
    """One decimated executor sample (robot time, base frame, SI units).

    ``step_index`` is 0-based; ``errors`` maps ``"<step name>/<index>:<type>"`` (the
    controller's 1-based index in its step) to its error size (m, rad or N).
    """

    time_s: float
    step_index: int
    tcp_position: tuple[float, float, float]
    tcp_quaternion: tuple[float, float, float, float]
    force_measured: tuple[float, float, float]
    force_commanded: tuple[float, float, float]
    gripper_width_m: float
    errors: dict[str, float] = field(default_factory=dict)
    joint_positions: tuple[float, ...] = ()
    """The arm's joints (rad), in the robot's order."""


TelemetryCallback = Callable[[TelemetrySample], None]


class Regrounder(Protocol):
    """Re-grounds the rest of a program from a new observation (``executor.regrounding``)."""

    def reground(
        self, step: int, state: RobotState, program: Program, held: tuple[str, ...]
    ) -> tuple[Program | None, Regrounding]:
        """Before ``step`` (0-based): the recompiled program (None: go on with ``program``,
        e.g. a peer did not answer) and the point's record, which names the remaining
        subtasks whose goal already holds. ``held``: objects moving with
        the gripper. Raises a Gta2Error when the rest cannot run (a feature that is no
        longer found, a target that left the workspace)."""
        ...


class _StopRunError(Exception):
    """Internal: end the run with a status and a reason."""

    def __init__(self, status: str, reason: str) -> None:
        super().__init__(reason)
        self.status = status
        self.reason = reason


def envelope_violation(
    state: RobotState, setpoint: SetPoint, envelope: SafetyEnvelope
) -> str | None:
    """Why this tick leaves the envelope, or None: set-point box, measured force, robot report."""
    low, high = envelope.workspace_min_m, envelope.workspace_max_m
    for i, axis in enumerate("xyz"):
        value = float(setpoint.position[i])
        if not low[i] <= value <= high[i]:
            return (
                f"set-point {axis} = {value:.3f} m leaves the workspace "
                f"[{low[i]:.3f}, {high[i]:.3f}] m"
            )
    force = vector_norm(state.wrench[:3])
    if force > envelope.max_force_n:
        return f"measured force {force:.1f} N > max_force_n {envelope.max_force_n:.1f} N"
    if state.violations:
        return "robot clamped: " + "; ".join(state.violations)
    return None


class ProgramRunner:
    """Runs programs on one robot (see the module docstring)."""

    def __init__(
        self,
        robot: Robot,
        settings: ExecutorSettings,
        *,
        telemetry: TelemetryCallback | None = None,
        realtime: bool = False,
    ) -> None:
        self.robot = robot
        self.settings = settings
        self.telemetry = telemetry
        self.regrounder: Regrounder | None = None
        """Asked at every subtask boundary when set (one run's, like ``telemetry``)."""
        self.realtime = realtime
        self._busy = threading.Lock()
        self.dt_s = 1.0 / settings.rate_hz

    def run(self, program: Program, initial_state: RobotState | None = None) -> Execution:
        """Run every step of ``program``; ``initial_state`` saves one ``observe`` call."""
        if not self._busy.acquire(blocking=False):
            raise ConflictError(
                f"robot {self.robot.robot_id!r} is already running a program",
                hint="wait for the current execution to end",
            )
        try:
            return _Run(self, program).execute(initial_state)
        finally:
            self._busy.release()


class _Run:
    """The state of one execution (kept out of the runner so that it holds no run state)."""

    def __init__(self, runner: ProgramRunner, program: Program) -> None:
        self.runner = runner
        self.robot = runner.robot
        self.settings = runner.settings
        self.program = program
        self.envelope = program.envelope
        self.dt_s = runner.dt_s
        self.features = FeatureState(program.features)
        self.outcomes: list[StepOutcome] = []
        self.ticks = 0
        self.wall_start = time.monotonic()
        self.state: RobotState | None = None
        self.setpoint: SetPoint | None = None
        self.gripper: GripperAction = "open"
        self.gripper_width_m: float | None = None
        """Where the last opening stopped the fingers (m; None: all the way)."""
        self.regroundings: list[Regrounding] = []

    # --- robot I/O -----------------------------------------------------------------------------
    def _step_robot(self, command_request: StepRequest) -> RobotState:
        if self.runner.realtime:
            slot = self.wall_start + (self.ticks + 1) * self.dt_s
            delay = slot - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        try:
            state = self.robot.step(command_request)
        except Exception as exc:
            raise _StopRunError("aborted", f"robot error: {exc}") from exc
        self.ticks += 1
        self.features.update(state.tcp_pose)
        self.state = state
        return state

    def _safe_stop(self) -> None:
        if self.state is None:
            return
        hold = hold_command(
            self.state.tcp_pose, self.gripper, self.settings, self.envelope, self.gripper_width_m
        )
        for _ in range(max(1, round(self.settings.safe_stop_s / self.dt_s))):
            try:
                self.state = self.robot.step(StepRequest(command=hold, duration_s=self.dt_s))
            except Exception:
                logger.exception("safe stop: the robot did not take the hold command")
                return

    # --- the run -------------------------------------------------------------------------------
    def execute(self, initial_state: RobotState | None) -> Execution:
        """Run the program; every ending, good or bad, is an :class:`Execution`."""
        try:
            self.state = initial_state or self.robot.observe().robot_state
        except Exception as exc:
            return self._execution("aborted", f"robot error: {exc}", 0.0)
        start_time = self.state.time_s
        self._start()
        try:
            index = 0
            while index < len(self.program.steps):
                if self._at_subtask_boundary(index):
                    index = self._reground(index)
                    if index == len(self.program.steps):
                        break
                self._run_step(index, self.program.steps[index])
                index += 1
        except _StopRunError as stop:
            self._safe_stop()
            return self._execution(stop.status, stop.reason, start_time)
        except BaseException:
            self._safe_stop()
            raise
        return self._execution("completed", "", start_time)

    def _start(self) -> None:
        assert self.state is not None
        self.features.update(self.state.tcp_pose)
        self.setpoint = SetPoint.at(self.state.tcp_pose)
        self.gripper = "close" if self.state.holding else "open"
        if self.state.holding:
            # A tool in hand can be long (a brush's bristles sit ~10 cm past the TCP): look
            # further than for a grasp closing on an object.
            owner = self.features.nearest_object(self.settings.tool_attach_radius_m)
            if owner is not None:
                self.features.attach(owner, "grasp")

    def _at_subtask_boundary(self, index: int) -> bool:
        """A re-observation point: a new subtask begins and the rest reads some feature
        (a rest that only works the gripper has nothing to look at)."""
        steps = self.program.steps
        return (
            self.runner.regrounder is not None
            and index > 0
            and steps[index].name != steps[index - 1].name
            and any(c.features() for s in steps[index:] for c in s.controllers)
        )

    def _reground(self, index: int) -> int:
        """Re-ground the rest of the program from a new observation; the features of held
        objects keep following the gripper. Returns the step to run next: the subtasks
        from ``index`` on whose goal the re-observation shows already holds are skipped."""
        assert self.runner.regrounder is not None and self.state is not None
        held = tuple(sorted(self.features.attached))
        try:
            program, record = self.runner.regrounder.reground(index, self.state, self.program, held)
        except Gta2Error as exc:
            self.regroundings.append(
                Regrounding(step=index, time_s=self.state.time_s, error=exc.message)
            )
            raise _StopRunError(
                "aborted", f"re-grounding before step {index + 1}: {exc.message}"
            ) from exc
        except Exception as exc:  # a bug there must not stop a run the program can finish
            logger.exception("re-grounding before step %d failed", index + 1)
            self.regroundings.append(
                Regrounding(
                    step=index,
                    time_s=self.state.time_s,
                    error=f"{type(exc).__name__}: {exc}; the run goes on with the program it had",
                )
            )
            return index
        if program is not None and len(program.steps) != len(self.program.steps):
            record = record.model_copy(
                update={
                    "error": f"the recompiled program has {len(program.steps)} steps, not "
                    f"{len(self.program.steps)}; the run goes on with the program it had"
                }
            )
        elif program is not None:
            moved = self.features.reground(self.program.features, program.features)
            record = record.model_copy(
                update={"moved_m": {k: round(v, 4) for k, v in moved.items()}}
            )
            self.program = program
        self.regroundings.append(record)
        logger.info("%s", record.model_dump(exclude_defaults=True))
        return self._skip_met(index, set(record.goals_met) if program is not None else set())

    def _skip_met(self, index: int, met: set[str]) -> int:
        """Record the steps from ``index`` on whose subtask's goal holds as skipped; the
        index of the first one that is not."""
        steps = self.program.steps
        while index < len(steps) and steps[index].name in met:
            self._record(
                index,
                steps[index],
                "skipped",
                message="its subtask's goal already held at the re-observation",
            )
            index += 1
        return index

    def _run_step(self, index: int, step: ProgramStep) -> None:
        assert self.state is not None and self.setpoint is not None
        try:
            run = StepRun(
                step,
                self.features,
                self.settings,
                self.envelope,
                self.gripper,
                gripper_width_m=self.gripper_width_m,
            )
        except Gta2Error as exc:
            self._record(index, step, "aborted", message=str(exc))
            raise _StopRunError("aborted", f"step {index + 1} {step.name}: {exc}") from exc
        started = self.state.time_s
        # A robot whose clock does not advance must still time out.
        max_ticks = int(np.ceil(step.timeout_s / self.dt_s)) + 1
        max_force = 0.0
        try:
            for tick_index in range(max_ticks + 1):
                elapsed = self.state.time_s - started
                tick = run.tick(self.state, elapsed, self.dt_s)
                self.gripper, self.gripper_width_m = run.gripper, run.gripper_width_m
                if tick.status == "converged":
                    self._record(
                        index,
                        step,
                        "converged",
                        elapsed=elapsed,
                        errors=run.final_errors(),
                        max_force=max_force,
                    )
                    return
                if tick.status == "timeout" or tick_index == max_ticks:
                    self._record(
                        index,
                        step,
                        "timeout",
                        elapsed=elapsed,
                        errors=run.final_errors(),
                        max_force=max_force,
                    )
                    raise _StopRunError("failed", f"step {index + 1} {step.name} timed out")
                self._advance(tick)
                max_force = max(max_force, vector_norm(self.state.wrench[:3]))
                violation = envelope_violation(self.state, self.setpoint, self.envelope)
                if violation is not None:
                    self._record(
                        index,
                        step,
                        "aborted",
                        elapsed=elapsed,
                        errors=run.final_errors(),
                        max_force=max_force,
                        message=violation,
                    )
                    raise _StopRunError("aborted", f"step {index + 1} {step.name}: {violation}")
                self._publish(index, tick)
        finally:
            run.finish()

    def _advance(self, tick: StepTick) -> None:
        assert self.state is not None and self.setpoint is not None
        self.setpoint.advance(
            tick.command, self.state.tcp_pose, self.dt_s, self.settings, self.envelope
        )
        command = self.setpoint.command(
            tick.command, self.gripper, self.settings, self.envelope, self.gripper_width_m
        )
        self._step_robot(StepRequest(command=command, duration_s=self.dt_s))

    def _record(
        self,
        index: int,
        step: ProgramStep,
        status: str,
        *,
        elapsed: float = 0.0,
        errors: dict[str, float] | None = None,
        max_force: float = 0.0,
        message: str = "",
    ) -> None:
        self.outcomes.append(
            StepOutcome(
                index=index,
                name=step.name,
                status=status,  # type: ignore[arg-type]
                duration_s=round(elapsed, 6),
                final_errors=errors or {},
                max_force_n=round(max_force, 3),
                message=message,
            )
        )
        logger.info(
            "step %d %s: %s after %.2f s %s", index + 1, step.name, status, elapsed, message
        )

    def _publish(self, index: int, tick: StepTick) -> None:
        callback = self.runner.telemetry
        if callback is None or self.ticks % self.settings.telemetry_every != 0:
            return
        assert self.state is not None
        force = tick.command.force_directions.T @ tick.command.force_n
        sample = TelemetrySample(
            time_s=self.state.time_s,
            step_index=index,
            tcp_position=self.state.tcp_pose.position,
            tcp_quaternion=self.state.tcp_pose.quaternion,
            force_measured=tuple(float(f) for f in self.state.wrench[:3]),  # type: ignore[arg-type]
            force_commanded=tuple(float(f) for f in force),  # type: ignore[arg-type]
            gripper_width_m=self.state.gripper_width_m,
            joint_positions=tuple(self.state.joint_positions),
            errors={
                f"{self.program.steps[index].name}/{o.label}": o.error
                for o in tick.objectives
                if o.kind != "gripper"
            },
        )
        try:
            callback(sample)
        except Exception:
            logger.exception("telemetry callback failed; the run goes on")

    def _execution(self, status: str, reason: str, start_time: float) -> Execution:
        for index in range(len(self.outcomes), len(self.program.steps)):
            step = self.program.steps[index]
            self.outcomes.append(
                StepOutcome(index=index, name=step.name, status="skipped", duration_s=0.0)
            )
        end_time = self.state.time_s if self.state is not None else start_time
        return Execution(
            status=status,  # type: ignore[arg-type]
            robot_id=self.robot.robot_id,
            steps=self.outcomes,
            sim_time_s=round(end_time - start_time, 6),
            wall_time_s=round(time.monotonic() - self.wall_start, 6),
            ticks=self.ticks,
            reason=reason,
            regroundings=self.regroundings,
        )
