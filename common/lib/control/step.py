"""One program step at run time: its controllers, gripper timing, attachment and termination.

* **Start.** A controller whose ``control`` feature lies on an object nobody holds *carries*
  that object for the step (its features move with the TCP, then stay where the step left
  them): the robot is assumed to move what it controls, e.g. a drawer it pushes. The
  controllers are then built from the feature values at the step's start.
* **Rates** are capped by the step's ``max_speed_mps`` and by :data:`ENVELOPE_MARGIN` of the
  envelope's linear and angular limits: each objective's rate, and the composed TCP twist
  (several single-row objectives together, or a lever arm, could otherwise add up).
* **Gripper timing.** ``GripperControl(s, t)`` fires at τ ≥ t; ``t = 1`` fires once every
  other objective has been converged for ``settle_ticks`` ticks.
* **Attachment.** When a close command has settled and the robot reports ``holding``, the
  object with a keypoint nearest the TCP (within ``attach_radius_m``) is attached; an open
  command detaches every grasped object at once.
* **Termination.** The step has converged when every objective (positions/angles within
  tolerance, trajectories complete, forces within tolerance, gripper settled) has been done
  for ``settle_ticks`` consecutive ticks; it times out at ``timeout_s`` of robot time. The
  part of a translational error that lies along a force-controlled direction does not count
  (the force row owns that direction: a 3-D waypoint on a surface converges in the plane).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from common.contracts.program import ProgramStep
from common.contracts.robot import RobotState, SafetyEnvelope
from common.lib.control.composition import TaskCommand, compose, force_subspace, limit_twist
from common.lib.control.features import FeatureState
from common.lib.control.library import (
    build_controller,
    controlled_features,
    controller_label,
    evaluated_last,
)
from common.lib.control.objective import GripperAction, Objective, TickContext
from common.lib.geometry import vector_norm
from common.runtime.settings import ExecutorSettings

logger = logging.getLogger(__name__)

StepStatus = Literal["running", "converged", "timeout"]

ENVELOPE_MARGIN = 0.9
"""Rates stay below this fraction of the envelope's speed limits, so the robot never clamps
a command that sits exactly on its limit."""


@dataclass(frozen=True)
class StepTick:
    """What one tick of a step produced."""

    objectives: list[Objective]
    command: TaskCommand
    status: StepStatus


class StepRun:
    """Runs one :class:`~common.contracts.program.ProgramStep` tick by tick (no robot I/O)."""

    def __init__(
        self,
        step: ProgramStep,
        features: FeatureState,
        settings: ExecutorSettings,
        envelope: SafetyEnvelope,
        gripper: GripperAction,
        *,
        gripper_width_m: float | None = None,
    ) -> None:
        self.step = step
        self.features = features
        self.settings = settings
        self.envelope = envelope
        self.gripper: GripperAction = gripper
        self.gripper_width_m = gripper_width_m
        """Where the gripper's last opening stops (m; None: all the way)."""
        for spec in step.controllers:
            for feature in controlled_features(spec):
                if not features.moves_with_robot(feature):
                    for owner in features.objects_of(feature):
                        features.attach(owner, "carry")
        self.controllers = [
            build_controller(spec, controller_label(i, spec), features, step.duration_s)
            for i, spec in enumerate(step.controllers, start=1)
        ]
        self.objectives: list[Objective] = []
        self._done_ticks = 0
        self._others_ticks = 0
        self._grasp_checked = False

    def _context(self, state: RobotState, elapsed_s: float, dt_s: float) -> TickContext:
        return TickContext(
            features=self.features,
            settings=self.settings,
            elapsed_s=elapsed_s,
            duration_s=self.step.duration_s,
            dt_s=dt_s,
            max_speed_mps=min(
                self.step.max_speed_mps, ENVELOPE_MARGIN * self.envelope.max_speed_mps
            ),
            max_angular_speed_radps=ENVELOPE_MARGIN * self.envelope.max_angular_speed_radps,
            wrench=np.asarray(state.wrench, dtype=float),
            gripper_width_m=state.gripper_width_m,
            holding=state.holding,
            others_done=self._others_ticks >= self.settings.settle_ticks,
        )

    def tick(self, state: RobotState, elapsed_s: float, dt_s: float) -> StepTick:
        """Evaluate every controller at ``elapsed_s`` (robot time since the step's start).

        The features must already reflect ``state`` (:meth:`FeatureState.update`).
        """
        ctx = self._context(state, elapsed_s, dt_s)
        objectives: list[Objective | None] = [None] * len(self.controllers)
        for i, controller in enumerate(self.controllers):
            if not evaluated_last(controller):
                objectives[i] = controller.objective(ctx)
        others = [o for o in objectives if o is not None]
        forces, _ = force_subspace([o for o in others if o.kind == "force"])
        others_done = all(self._converged(o, forces) for o in others)
        self._others_ticks = self._others_ticks + 1 if others_done else 0
        ctx = replace(ctx, others_done=self._others_ticks >= self.settings.settle_ticks)
        for i, controller in enumerate(self.controllers):
            if evaluated_last(controller):
                objectives[i] = controller.objective(ctx)
        self.objectives = [o for o in objectives if o is not None]
        command = limit_twist(
            compose(self.objectives), ctx.max_speed_mps, ctx.max_angular_speed_radps
        )
        self._gripper_events(command.gripper, command.gripper_width_m, state.holding)
        done = all(self._converged(o, command.force_directions) for o in self.objectives)
        self._done_ticks = self._done_ticks + 1 if done else 0
        status: StepStatus = "running"
        if self._done_ticks >= self.settings.settle_ticks:
            status = "converged"
        elif elapsed_s >= self.step.timeout_s:
            status = "timeout"
        return StepTick(objectives=self.objectives, command=command, status=status)

    def _converged(self, objective: Objective, force_directions: np.ndarray) -> bool:
        """``objective.done``, or for a translational one: done outside the force directions."""
        if objective.done or objective.kind != "translational" or not len(force_directions):
            return objective.done
        if not objective.complete:
            return False
        error = objective.rows.T @ objective.errors  # rows are orthonormal
        free = error - force_directions.T @ (force_directions @ error)
        return vector_norm(free) <= self.settings.position_tolerance_m

    def _gripper_events(
        self, action: GripperAction | None, width_m: float | None, holding: bool
    ) -> None:
        if action == "open" and self.gripper == "close":
            released = self.features.detach_all("grasp")
            if released:
                logger.info("released %s", ", ".join(released))
        if action is not None:
            self.gripper = action
            self.gripper_width_m = width_m if action == "open" else None
        grasped = "grasp" in self.features.attached.values()
        closed = any(
            o.kind == "gripper" and o.done and o.gripper == "close" for o in self.objectives
        )
        if closed and holding and not grasped and not self._grasp_checked:
            self._grasp_checked = True
            owner = self.features.nearest_object(self.settings.attach_radius_m)
            if owner is None:
                logger.warning(
                    "gripper holds something, but no object keypoint is within %.3f m of the TCP",
                    self.settings.attach_radius_m,
                )
            else:
                self.features.attach(owner, "grasp")

    def finish(self) -> None:
        """End the step: objects carried for it stay where they are."""
        self.features.detach_all("carry")

    def final_errors(self) -> dict[str, float]:
        """Controller label → size of its last error (m, rad or N); gripper excluded."""
        return {o.label: round(o.error, 6) for o in self.objectives if o.kind != "gripper"}
