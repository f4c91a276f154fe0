"""PosAlign(k1, k2, a, o): drive ``a·(p1 − p2)`` to the offset ``o`` (translational).

Notation: ``p1`` the control keypoint, ``p2`` the reference keypoint (base frame, m), ``a``
the task axis (unit). The desired rate is the controlled point's velocity along each row.
With an axis: one row ``a``; error ``e = o − a·(p1 − p2)`` (m); rate ``clip(k·e, ±v_max)``.
Without an axis: three rows (base axes), ``e = o − (p1 − p2)`` with ``o`` a 3-vector, rate
``k·e`` with its norm clipped to ``v_max``.

``k`` is ``ExecutorSettings.position_gain_per_s``; ``v_max`` the step's ``max_speed_mps``.
A control point off the TCP (a held tool's tip) reports its lever arm ``p1 − TCP``. A
reference that moves with the robot is read at the step's start
(:class:`~common.lib.control.features.Reference`).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from common.lib.control.controllers.base import (
    ControllerBase,
    FeatureShow,
    FieldQuantity,
    OffsetParam,
    axis_field,
    field_quantities,
    keypoint_field,
    relation,
)
from common.lib.control.controllers.kind import PlanContext, PlanHint, ReferencedController
from common.lib.control.features import AxisText, FeatureState, KeypointText
from common.lib.control.notation import triple
from common.lib.control.objective import Objective, TickContext, saturate, tracking
from common.lib.geometry import clip_norm


class PosAlignController(ReferencedController):
    """Grounded :class:`PosAlign` (see the module docstring)."""

    spec: PosAlign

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
        arm = features.lever_arm(self.spec.control)
        return tracking(
            self.label, ctx, "translational", rows=rows, rates=rates, errors=errors, lever_arm=arm
        )


class PosAlign(ControllerBase):
    """Drive ``axis·(control − reference)`` to ``offset`` (m): one translational row.

    Without ``axis``, all three translational rows: ``control − reference`` is driven to the
    ``offset`` 3-vector (base frame; a scalar here must be 0).
    """

    type: Literal["PosAlign"] = "PosAlign"
    control: KeypointText = keypoint_field("the keypoint that is moved")
    reference: KeypointText = keypoint_field("the keypoint it is placed relative to")
    axis: AxisText | None = axis_field(
        "the task axis (unit); none: all three base-frame directions", None
    )
    offset: OffsetParam = Field(
        0.0,
        description="target of axis·(control − reference), m; without an axis a 3-vector "
        "[x, y, z] in m, base frame",
    )

    prompt = (
        "translational: drive `axis·(control − reference)` to `offset` (m). `control` and "
        "`reference` are keypoints. Without `axis`, all three directions: `control − reference` "
        "is driven to the 3-vector `offset` [x, y, z] (base frame, m)"
    )
    order = 10
    quantities = field_quantities(offset=FieldQuantity("length", frozenset({"scalar", "vector3"})))
    runtime = PosAlignController

    @model_validator(mode="after")
    def _offset_matches_axis(self) -> PosAlign:
        if self.axis is not None and isinstance(self.offset, tuple):
            raise ValueError("offset: with an axis the offset is a scalar along it (m)")
        if self.axis is None and isinstance(self.offset, float) and self.offset != 0.0:
            raise ValueError(
                "offset: without an axis the offset is a 3-vector in the base frame (m); "
                "give an axis for a scalar offset"
            )
        return self

    def listing(self, show: FeatureShow) -> str:
        """``PosAlign(eef_tcp → ball_body_center @ (…), along world_z, offset 0.100 m)``."""
        if self.axis is None:
            return f"PosAlign({relation(self, show)}, offset {triple(self.offset)} m)"  # type: ignore[arg-type]
        return (
            f"PosAlign({relation(self, show)}, along {show(self.axis)}, "
            f"offset {float(self.offset):.3f} m)"  # type: ignore[arg-type]
        )

    def plan(self, controller: PosAlignController, ctx: PlanContext) -> PlanHint:
        """The target ``p2 + o·a`` (checked when its inputs are known); the point moves there,
        along the axis only when there is one."""
        target = controller.target(ctx.features)
        checked = ctx.checkable(self.reference, self.axis)
        return PlanHint(
            targets=target[None, :] if checked else np.zeros((0, 3)),
            end=target,
            end_along=None if self.axis is None else ctx.features.axis(self.axis),
        )
