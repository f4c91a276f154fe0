"""PosAlign and PosWaypoint: translational objectives on a controlled keypoint.

Notation: ``p1`` the control keypoint, ``p2`` the reference keypoint (base frame, m), ``a``
the task axis (unit). Desired rates are the controlled point's velocity along each row.

* ``PosAlign(k1, k2, a, o)``: one row ``a``; error ``e = o − a·(p1 − p2)`` (m); rate
  ``clip(k·e, ±v_max)``. Without an axis: three rows (base axes), ``e = o − (p1 − p2)``,
  rate ``k·e`` with its norm clipped to ``v_max``.
* ``PosWaypoint(k1, k2, a, [o_n])``: the relative position ``p1 − p2`` follows a polyline from
  its value at the step's start through the offsets, timed by a minimum-jerk profile over the
  step's duration (:mod:`common.lib.control.profile`); rate = feed-forward + ``k·`` tracking error.
  A 3-vector offset is expressed in :func:`common.lib.geometry.task_frame` of ``a`` (read at the
  step's start) and makes the objective three-dimensional; if every offset is a scalar the
  objective is the single row ``a``. Done when τ ≥ 1 and the error to the last offset is within
  tolerance.

``k`` is ``ExecutorSettings.position_gain_per_s``; ``v_max`` the step's ``max_speed_mps``.
A control point off the TCP (a held tool's tip) reports its lever arm ``p1 − TCP``.
"""

from __future__ import annotations

import numpy as np

from common.contracts.controllers import PosAlign, PosWaypoint
from common.contracts.features import KeypointFeature
from common.lib.control.features import FeatureState, Reference
from common.lib.control.objective import Objective, TickContext, saturate
from common.lib.control.profile import PolylineProfile
from common.lib.geometry import clip_norm, task_frame


def _lever_arm(features: FeatureState, control: KeypointFeature) -> np.ndarray:
    arm = features.lever_arm(control)
    return np.zeros(3) if arm is None else arm


class PosAlignController:
    """Grounded :class:`~common.contracts.controllers.PosAlign` (see the module docstring)."""

    def __init__(self, spec: PosAlign, label: str, features: FeatureState) -> None:
        self.spec = spec
        self.label = label
        self.reference = Reference(features, spec.reference)

    def target(self, features: FeatureState) -> np.ndarray:
        """Where the control point should be along the controlled rows (m, base frame).

        With an axis this is ``p2 + o·a`` (only its component along ``a`` is controlled).
        """
        p2 = self.reference.value(features)
        if self.spec.axis is None:
            return p2 + np.asarray(self.spec.offset, dtype=float)
        return p2 + float(self.spec.offset) * features.axis(self.spec.axis)

    def objective(self, ctx: TickContext) -> Objective:
        """The translational objective for this tick."""
        features = ctx.features
        relative = features.point(self.spec.control) - self.reference.value(features)
        gain = ctx.settings.position_gain_per_s
        if self.spec.axis is None:
            rows = np.eye(3)
            errors = np.asarray(self.spec.offset, dtype=float) - relative
            rates = clip_norm(gain * errors, ctx.max_speed_mps)
        else:
            axis = features.axis(self.spec.axis)
            rows = axis[None, :]
            errors = np.array([float(self.spec.offset) - float(axis @ relative)])
            rates = saturate(gain * errors, ctx.max_speed_mps)
        return Objective(
            label=self.label,
            kind="translational",
            rows=rows,
            rates=rates,
            errors=errors,
            done=bool(np.linalg.norm(errors) <= ctx.settings.position_tolerance_m),
            lever_arm=_lever_arm(features, self.spec.control),
        )


class PosWaypointController:
    """Grounded :class:`~common.contracts.controllers.PosWaypoint` (see the module docstring)."""

    def __init__(
        self, spec: PosWaypoint, label: str, features: FeatureState, duration_s: float
    ) -> None:
        self.spec = spec
        self.label = label
        self.reference = Reference(features, spec.reference)
        axis = features.axis(spec.axis)
        relative = features.point(spec.control) - self.reference.value(features)
        offsets = list(spec.offsets)
        self._scalar = all(isinstance(o, float) for o in offsets)
        if self._scalar:
            self._axis: np.ndarray | None = axis
            points = [[float(axis @ relative)], *([float(o)] for o in offsets)]
        else:
            self._axis = None
            frame = task_frame(axis)
            points = [relative]
            for offset in offsets:
                if isinstance(offset, float):
                    points.append(offset * axis)
                else:
                    points.append(frame @ np.asarray(offset, dtype=float))
        self.profile = PolylineProfile(np.array(points, dtype=float), duration_s)

    def waypoints(self, features: FeatureState) -> np.ndarray:
        """The control point's waypoints (n×3, m, base frame) for the current reference.

        For a scalar (single-row) waypoint list only the component along the axis is meant.
        """
        p2 = self.reference.value(features)
        if self._axis is not None:
            return p2 + self.profile.points[1:] * self._axis
        return p2 + self.profile.points[1:]

    def objective(self, ctx: TickContext) -> Objective:
        """The translational objective for this tick (feed-forward + feedback)."""
        features = ctx.features
        relative = features.point(self.spec.control) - self.reference.value(features)
        wanted, feed_forward = self.profile.sample(ctx.elapsed_s)
        gain = ctx.settings.position_gain_per_s
        if self._axis is not None:
            axis = features.axis(self.spec.axis)
            rows = axis[None, :]
            errors = wanted - np.array([float(axis @ relative)])
            rates = saturate(feed_forward + gain * errors, ctx.max_speed_mps)
        else:
            rows = np.eye(3)
            errors = wanted - relative
            rates = clip_norm(feed_forward + gain * errors, ctx.max_speed_mps)
        complete = ctx.elapsed_s >= self.profile.duration_s
        return Objective(
            label=self.label,
            kind="translational",
            rows=rows,
            rates=rates,
            errors=errors,
            done=complete and bool(np.linalg.norm(errors) <= ctx.settings.position_tolerance_m),
            complete=complete,
            lever_arm=_lever_arm(features, self.spec.control),
        )
