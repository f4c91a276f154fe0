"""ForceConstant(a, f): push with a constant force along an axis (a force row).

The TCP pushes on the environment with ``f`` newtons along ``a`` (``ForceConstant(-world_z,
5)`` presses down with 5 N). A negative ``f`` pushes along ``-a``. That direction leaves
motion control (see :mod:`common.lib.control.composition`).

The measured push is ``−wrench_force · a``: the wrist sensor reports the force the environment
exerts on the tool, which opposes the push (pressing down with 5 N reads about +5 N in z).
Error ``e = f − push`` (N); converged when ``|e| ≤ ExecutorSettings.force_tolerance_n``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from common.lib.control.controllers.base import (
    ControllerBase,
    FeatureShow,
    FieldQuantity,
    ScalarParam,
    axis_field,
    field_quantities,
)
from common.lib.control.controllers.kind import PlanContext, PlanHint
from common.lib.control.features import AxisText, FeatureState
from common.lib.control.objective import Objective, TickContext


def measured_push(wrench: np.ndarray, direction: np.ndarray) -> float:
    """Force (N) with which the tool pushes along ``direction``, from the measured wrench."""
    return float(-np.asarray(wrench[:3], dtype=float) @ direction)


class ForceConstantController:
    """Grounded :class:`ForceConstant`."""

    def __init__(
        self, spec: ForceConstant, label: str, features: FeatureState, duration_s: float = 0.0
    ) -> None:
        del features, duration_s  # the axis is read every tick; a set-point has no timing
        self.spec = spec
        self.label = label

    def objective(self, ctx: TickContext) -> Objective:
        """The force objective for this tick (rows: push direction; ``force_n``: its size)."""
        direction = ctx.features.axis(self.spec.axis)
        force = float(self.spec.force)
        if force < 0.0:
            direction, force = -direction, -force
        error = force - measured_push(ctx.wrench, direction)
        return Objective(
            label=self.label,
            kind="force",
            rows=direction[None, :],
            rates=np.zeros(1),
            errors=np.array([error]),
            done=abs(error) <= ctx.settings.force_tolerance_n,
            force_n=np.array([force]),
        )


class ForceConstant(ControllerBase):
    """Hold a force of ``force`` newtons along ``axis``; that direction leaves motion control."""

    type: Literal["ForceConstant"] = "ForceConstant"
    axis: AxisText = axis_field("the direction to push along")
    force: ScalarParam = Field(description="N, pushed along the axis (negative: against it)")

    prompt = (
        "push with `force` newtons along `axis`; that direction leaves position control. "
        "`ForceConstant(-world_z, 5)` presses down with 5 N"
    )
    order = 50
    quantities = field_quantities(force=FieldQuantity("force", frozenset({"scalar"})))
    runtime = ForceConstantController

    def listing(self, show: FeatureShow) -> str:
        """``ForceConstant(along -surface_normal(…) @ (…), 5.0 N)``."""
        return f"ForceConstant(along {show(self.axis)}, {float(self.force):.1f} N)"  # type: ignore[arg-type]

    def plan(self, controller: ForceConstantController, ctx: PlanContext) -> PlanHint:
        """The push's size, for the envelope's force limit."""
        del controller, ctx
        return PlanHint(force_n=abs(float(self.force)))  # type: ignore[arg-type]
