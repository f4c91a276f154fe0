"""PosWaypoint(k1, k2, a, [o_n]): PosAlign through a sequence of offsets (translational).

The relative position ``p1 − p2`` (control minus reference keypoint, base frame, m) follows a
polyline from its value at the step's start through the offsets, timed by a minimum-jerk
profile over the step's duration (:mod:`common.lib.control.profile`); rate = feed-forward +
``k·`` tracking error. A 3-vector offset is expressed in the task frame of ``a``
(:func:`common.lib.control.frames.task_frame`, read at the step's start) and makes the
objective three-dimensional; if every offset is a scalar the objective is the single row
``a``. Done when τ ≥ 1 and the error to the last offset is within tolerance.

``k`` is ``ExecutorSettings.position_gain_per_s``; ``v_max`` the step's ``max_speed_mps``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from common.lib.control.controllers.base import (
    ControllerBase,
    FeatureShow,
    FieldQuantity,
    OffsetListParam,
    axis_field,
    field_quantities,
    keypoint_field,
    relation,
    require_items,
)
from common.lib.control.controllers.kind import PlanContext, PlanHint, ReferencedController
from common.lib.control.features import AxisText, FeatureState, KeypointText
from common.lib.control.frames import task_frame
from common.lib.control.notation import triple
from common.lib.control.objective import Objective, TickContext, saturate, tracking
from common.lib.control.profile import PolylineProfile
from common.lib.geometry import clip_norm


class PosWaypointController(ReferencedController):
    """Grounded :class:`PosWaypoint` (see the module docstring)."""

    spec: PosWaypoint

    def __init__(
        self, spec: PosWaypoint, label: str, features: FeatureState, duration_s: float
    ) -> None:
        super().__init__(spec, label, features)
        axis = features.axis(spec.axis)
        relative = features.point(spec.control) - self.reference.value(features)
        offsets = list(spec.offsets)
        self.scalar = all(isinstance(o, float) for o in offsets)  # one row along the axis
        if self.scalar:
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
        arm = features.lever_arm(self.spec.control)
        return tracking(
            self.label,
            ctx,
            "translational",
            rows=rows,
            rates=rates,
            errors=errors,
            lever_arm=arm,
            complete=complete,
        )


class PosWaypoint(ControllerBase):
    """Like PosAlign through a sequence of offsets (m).

    Each offset is a scalar along ``axis`` or a 3-vector in the task frame whose z is
    ``axis`` (see :func:`common.lib.control.frames.task_frame`).
    """

    type: Literal["PosWaypoint"] = "PosWaypoint"
    control: KeypointText = keypoint_field("the keypoint that is moved")
    reference: KeypointText = keypoint_field("the keypoint the offsets are relative to")
    axis: AxisText = axis_field("the task axis (unit): z of the offsets' task frame")
    offsets: OffsetListParam = Field(
        description="waypoints of control − reference in order, m: a number is along the "
        "axis, a 3-vector [x, y, z] is in the task frame of the axis"
    )

    prompt = (
        "the relative position `control − reference` follows the list `offsets` in order "
        "over the step's duration; a number is an offset along `axis`, a 3-vector [x, y, z] is in "
        "the task frame whose z is `axis` (its x is world_x projected perpendicular to `axis`)"
    )
    order = 20
    quantities = field_quantities(
        offsets=FieldQuantity("length", frozenset({"scalar_list", "vector3_list"}))
    )
    runtime = PosWaypointController

    @model_validator(mode="after")
    def _non_empty(self) -> PosWaypoint:
        require_items(self.offsets, "offsets: give at least one waypoint offset")
        return self

    def listing(self, show: FeatureShow) -> str:
        """``PosWaypoint(eef_tcp → … , along world_z, offsets [0.050, 0.000] m)``."""
        offsets = ", ".join(
            f"{o:.3f}" if isinstance(o, float) else triple(o)
            for o in self.offsets  # type: ignore[union-attr]
        )
        return (
            f"PosWaypoint({relation(self, show)}, along {show(self.axis)}, offsets [{offsets}] m)"
        )

    def plan(self, controller: PosWaypointController, ctx: PlanContext) -> PlanHint:
        """Every waypoint (checked when its inputs are known) and the polyline's length; the
        point ends at the last waypoint, along the axis only for scalar offsets."""
        points = controller.waypoints(ctx.features)
        known = ctx.start_known(self.control)
        return PlanHint(
            targets=points if ctx.checkable(self.reference, self.axis) else np.zeros((0, 3)),
            path_m=controller.profile.length if known else ctx.unknown_path_m,
            end=points[-1],
            end_along=ctx.features.axis(self.axis) if controller.scalar else None,
        )
