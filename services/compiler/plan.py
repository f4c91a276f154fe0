"""Compile-time walk through the steps: where each controller drives its point, how far.

The compiler builds the same run-time controllers the executor uses
(:mod:`common.lib.control`) on the grounded feature values and an *estimate* of the TCP: the
grounding's ``eef_tcp`` (the robot at capture time) if present, moved step by step to where
each step's position controllers on ``eef_tcp`` leave it (a held point moves the estimate
by its own displacement). Attachment follows the executor's rules: an object with a keypoint
within the attach radius of the first estimate is in hand, a close command attaches the
nearest object, an open detaches, and a controlled object nobody holds is carried for the
step. From that walk it gets, per step, what each controller kind's plan rule reports
(:class:`~common.lib.control.controllers.kind.PlanHint`, one rule per kind in
:mod:`common.lib.control.controllers`):

* ``targets`` — points to check against the workspace box (e.g. a PosAlign target
  ``p2 + o·a``, every PosWaypoint waypoint, every point of a DMP path). A target whose
  reference or axis moves with the robot is only checked when the TCP estimate is known.
* ``path_m``/``turn_rad`` — translational path length (m) and rotation (rad) of the step, for
  the default duration: the largest of the kinds' own paths and of each controlled point's
  move. Unknown start → :data:`DEFAULT_PATH_M`; an alignment counts :data:`DEFAULT_TURN_RAD`.
* ``dmp_peak_speed`` — label → peak speed (m/s) of its trajectory over a 1 s duration.
* ``forces`` — label → the size of each commanded push (N).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from common.contracts.controllers import ControllerBase
from common.contracts.features import is_keypoint
from common.contracts.grounding import Grounding
from common.contracts.program import ProgramFeature
from common.lib.control.controllers.kind import PlanContext, PlanHint
from common.lib.control.features import FeatureState
from common.lib.control.library import build_controller, controlled_features
from common.lib.geometry import arrays_to_pose
from common.runtime.settings import ExecutorSettings

DEFAULT_PATH_M = 0.15
"""Assumed travel of a step whose start is unknown (m)."""

DEFAULT_TURN_RAD = math.pi / 4
"""Assumed rotation of an alignment whose turn is not known before it runs (rad)."""

ATTACH_RADIUS_M = ExecutorSettings.model_fields["attach_radius_m"].default
"""The executor's default: an object with a keypoint this close to the TCP gets attached."""


@dataclass
class StepPlan:
    """What the walk learned about one step."""

    targets: list[tuple[str, np.ndarray]] = field(default_factory=list)
    path_m: float = 0.0
    turn_rad: float = 0.0
    dmp_peak_speed: dict[str, float] = field(default_factory=dict)
    forces: list[tuple[str, float]] = field(default_factory=list)

    def add(self, label: str, hint: PlanHint) -> None:
        """Take one controller's compile-time facts."""
        self.targets.extend((label, point) for point in hint.targets)
        self.path_m = max(self.path_m, hint.path_m)
        self.turn_rad = max(self.turn_rad, hint.turn_rad)
        if hint.peak_speed_mps is not None:
            self.dmp_peak_speed[label] = hint.peak_speed_mps
        if hint.force_n is not None:
            self.forces.append((label, hint.force_n))


def _initial_rotation(grounding: Grounding) -> np.ndarray:
    axes = [grounding.axes.get(f"eef_{a}") for a in "xyz"]
    if all(a is not None for a in axes):
        return np.column_stack([np.array(a.vector) for a in axes])  # type: ignore[union-attr]
    return np.eye(3)


class Planner:
    """Walks the steps in order, keeping the TCP estimate between them."""

    def __init__(self, table: dict[str, ProgramFeature], grounding: Grounding) -> None:
        self.features = FeatureState(table)
        tcp = grounding.keypoints.get("eef_tcp")
        self.tcp_known = tcp is not None
        self.tcp = np.array(tcp.position) if tcp is not None else np.zeros(3)
        self.rotation = _initial_rotation(grounding)
        self.features.update(arrays_to_pose(self.tcp, self.rotation))
        if self.tcp_known:
            self._grasp_nearest()  # a tool in hand at capture time

    def _grasp_nearest(self) -> None:
        if "grasp" in self.features.attached.values():
            return
        owner = self.features.nearest_object(ATTACH_RADIUS_M)
        if owner is not None:
            self.features.attach(owner, "grasp")

    def _carry_controlled(self, controllers: list[ControllerBase]) -> None:
        for spec in controllers:
            for feature in controlled_features(spec):
                if not self.features.moves_with_robot(feature):
                    for owner in self.features.objects_of(feature):
                        self.features.attach(owner, "carry")

    def _finish_step(self, hints: list[PlanHint]) -> None:
        """Move attached features to the new estimate, end carries, apply gripper actions."""
        self.features.update(arrays_to_pose(self.tcp, self.rotation))
        self.features.detach_all("carry")
        actions = [hint.gripper for hint in hints if hint.gripper is not None]
        if actions and actions[-1] == "open":
            self.features.detach_all("grasp")
        elif actions and self.tcp_known:
            self._grasp_nearest()

    def plan(self, labels: list[str], controllers: list[ControllerBase]) -> StepPlan:
        """Plan one step (grounded controllers in priority order) and move the estimate."""
        if self.tcp_known:
            self._carry_controlled(controllers)
        result = StepPlan()
        context = PlanContext(self.features, self.tcp_known, DEFAULT_PATH_M, DEFAULT_TURN_RAD)
        hints: list[PlanHint] = []
        starts: dict[str, np.ndarray] = {}
        ends: dict[str, np.ndarray] = {}
        for label, spec in zip(labels, controllers, strict=True):
            controller = build_controller(spec, label, self.features, 1.0)
            control = getattr(spec, "control", None)
            key = str(control) if control is not None and is_keypoint(control) else None
            if key is not None:
                starts.setdefault(key, self.features.point(control))  # type: ignore[arg-type]
            hint = spec.plan(controller, context)
            if key is not None and hint.end is not None:
                ends[key] = hint.reached(ends.get(key, starts[key]))
            result.add(label, hint)
            hints.append(hint)
        moves = {key: ends[key] - starts[key] for key in ends}
        for key, move in moves.items():
            known = self.tcp_known or key != "eef_tcp"
            result.path_m = max(
                result.path_m, float(np.linalg.norm(move)) if known else DEFAULT_PATH_M
            )
        if moves:
            # The TCP follows its own rows, else the largest move of a held point.
            self.tcp = self.tcp + moves.get("eef_tcp", max(moves.values(), key=np.linalg.norm))
        self._finish_step(hints)
        return result
