"""Compile-time walk through the steps: where each controller drives its point, how far.

The compiler builds the same run-time controllers the executor uses
(:mod:`common.lib.control`) on the grounded feature values and an *estimate* of the TCP: the
grounding's ``eef_tcp`` (the robot at capture time) if present, moved step by step to where
each step's position controllers on ``eef_tcp`` leave it (a held point moves the estimate
by its own displacement). Attachment follows the executor's rules: an object with a keypoint
within the attach radius of the first estimate is in hand, a close command attaches the
nearest object, an open detaches, and a controlled object nobody holds is carried for the
step. From that walk it gets, per step:

* ``targets`` — points to check against the workspace box: a PosAlign target
  ``p2 + o·a`` (with an axis: the point on the reference's line; without: ``p2 + o``),
  every PosWaypoint waypoint, and every point of a DMP path. A target whose reference or axis
  moves with the robot is only checked when the TCP estimate is known.
* ``path_m``/``turn_rad`` — translational path length (m) and rotation (rad) of the step, for
  the default duration. Unknown start → :data:`DEFAULT_PATH_M`; an AxisAlign counts
  :data:`DEFAULT_TURN_RAD`.
* ``dmp_peak_speed`` — label → peak speed (m/s) of its trajectory over a 1 s duration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from common.contracts.controllers import AxisAlign, ControllerBase, GripperControl
from common.contracts.features import EefTcp, is_keypoint
from common.contracts.grounding import Grounding
from common.contracts.program import ProgramFeature
from common.lib.control.features import FeatureState
from common.lib.control.library import build_controller, controlled_features
from common.lib.control.orientation import AxisWaypointController
from common.lib.control.position import PosAlignController, PosWaypointController
from common.lib.control.shapes import PlanarDMPController
from common.lib.geometry import arrays_to_pose
from common.runtime.settings import ExecutorSettings

DEFAULT_PATH_M = 0.15
"""Assumed travel of a step whose start is unknown (m)."""

DEFAULT_TURN_RAD = math.pi / 4
"""Assumed rotation of an AxisAlign (rad)."""

ATTACH_RADIUS_M = ExecutorSettings.model_fields["attach_radius_m"].default
"""The executor's default: an object with a keypoint this close to the TCP gets attached."""


@dataclass
class StepPlan:
    """What the walk learned about one step."""

    targets: list[tuple[str, np.ndarray]] = field(default_factory=list)
    path_m: float = 0.0
    turn_rad: float = 0.0
    dmp_peak_speed: dict[str, float] = field(default_factory=dict)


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

    def _finish_step(self, controllers: list[ControllerBase]) -> None:
        """Move attached features to the new estimate, end carries, apply gripper actions."""
        self.features.update(arrays_to_pose(self.tcp, self.rotation))
        self.features.detach_all("carry")
        actions = [c.state for c in controllers if isinstance(c, GripperControl)]
        if actions and actions[-1] == "open":
            self.features.detach_all("grasp")
        elif actions and self.tcp_known:
            self._grasp_nearest()

    def _static(self, *features: object) -> bool:
        return all(
            f is None or not self.features.moves_with_robot(f)  # type: ignore[arg-type]
            for f in features
        )

    def plan(self, labels: list[str], controllers: list[ControllerBase]) -> StepPlan:
        """Plan one step (grounded controllers in priority order) and move the estimate."""
        if self.tcp_known:
            self._carry_controlled(controllers)
        result = StepPlan()
        starts: dict[str, np.ndarray] = {}
        ends: dict[str, np.ndarray] = {}
        for label, spec in zip(labels, controllers, strict=True):
            controller = build_controller(spec, label, self.features, 1.0)
            control = getattr(spec, "control", None)
            if control is not None and is_keypoint(control):
                key = str(control)
                starts.setdefault(key, self.features.point(control))
                end = self._plan_position(
                    label, spec, controller, result, ends.get(key, starts[key])
                )
                if end is not None:
                    ends[key] = end
            self._plan_other(label, spec, controller, result)
        moves = {key: ends[key] - starts[key] for key in ends}
        for key, move in moves.items():
            known = self.tcp_known or key != "eef_tcp"
            result.path_m = max(
                result.path_m, float(np.linalg.norm(move)) if known else DEFAULT_PATH_M
            )
        if moves:
            # The TCP follows its own rows, else the largest move of a held point.
            self.tcp = self.tcp + moves.get("eef_tcp", max(moves.values(), key=np.linalg.norm))
        self._finish_step(controllers)
        return result

    def _checkable(self, spec: ControllerBase) -> bool:
        return self.tcp_known or self._static(
            getattr(spec, "reference", None), getattr(spec, "axis", None)
        )

    def _plan_position(
        self,
        label: str,
        spec: ControllerBase,
        controller: object,
        result: StepPlan,
        current: np.ndarray,
    ) -> np.ndarray | None:
        """Record a position controller's targets; returns where its control point ends."""
        if isinstance(controller, PosAlignController):
            target = controller.target(self.features)
            if self._checkable(spec):
                result.targets.append((label, target))
            return self._aligned(spec, target, current)
        if isinstance(controller, PosWaypointController):
            points = controller.waypoints(self.features)
            if self._checkable(spec):
                result.targets.extend((label, p) for p in points)
            known = self.tcp_known or not isinstance(getattr(spec, "control", None), EefTcp)
            result.path_m = max(
                result.path_m, controller.profile.length if known else DEFAULT_PATH_M
            )
            return self._aligned(spec, points[-1], current)
        if isinstance(controller, PlanarDMPController):
            path = controller.path()
            result.targets.extend((label, p) for p in path)
            segments = np.linalg.norm(np.diff(path, axis=0), axis=1)
            result.path_m = max(result.path_m, float(segments.sum()))
            speeds = np.linalg.norm(controller.rollout.velocity, axis=1)
            result.dmp_peak_speed[label] = float(speeds.max())
        return None

    def _plan_other(
        self, label: str, spec: ControllerBase, controller: object, result: StepPlan
    ) -> None:
        del label
        if isinstance(controller, AxisWaypointController):
            result.turn_rad = max(result.turn_rad, controller.profile.length)
        elif isinstance(spec, AxisAlign):
            result.turn_rad = max(result.turn_rad, DEFAULT_TURN_RAD)

    def _aligned(self, spec: ControllerBase, target: np.ndarray, current: np.ndarray) -> np.ndarray:
        """Where the control point ends: fully at ``target`` or moved along the axis only."""
        axis_feature = getattr(spec, "axis", None)
        offsets = getattr(spec, "offsets", None)
        scalar = offsets is not None and all(isinstance(o, float) for o in offsets)
        if axis_feature is None or (offsets is not None and not scalar):
            return target
        axis = self.features.axis(axis_feature)
        return current + axis * float(axis @ (target - current))
