"""GripperControl(s, t): open or close at a normalised subtask time, then wait for the fingers.

``GripperControl(s, t)`` fires when τ ≥ t; ``t = 1`` fires once every other objective of the
step has converged (``TickContext.others_done``). From then on it commands ``s``. It is done
when the fingers have settled: at least ``ExecutorSettings.gripper_settle_s`` after firing and
the width, low-passed with :data:`WIDTH_FILTER_S` (fingers chatter by a millimetre on a hard
edge), has not moved by more than 0.5 mm for the last 0.1 s (a closed gripper that blocks on
an object settles too).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from common.lib.control.controllers.base import (
    ControllerBase,
    FeatureShow,
    FieldQuantity,
    ScalarParam,
    field_quantities,
)
from common.lib.control.controllers.kind import PlanContext, PlanHint
from common.lib.control.features import FeatureState
from common.lib.control.objective import Objective, TickContext

WIDTH_STILL_M = 0.0005
"""A width change below this counts as "not moving" (m)."""

STILL_FOR_S = 0.1
"""How long the width must stay still (s)."""

WIDTH_FILTER_S = 0.05
"""Time constant of the width's low-pass filter (s)."""

MAX_OPENING_M = 0.2
"""No gripper opens wider than this (m): a larger ``by`` is a unit mistake."""


class GripperController:
    """Grounded :class:`GripperControl` (stateful: firing time)."""

    after_others = True
    """It reads ``TickContext.others_done``: the step evaluates it after the others."""

    def __init__(
        self, spec: GripperControl, label: str, features: FeatureState, duration_s: float = 0.0
    ) -> None:
        del features, duration_s
        self.spec = spec
        self.label = label
        self.fired_at_s: float | None = None
        self._width_ref = 0.0
        self._width = 0.0
        self._still_since_s = 0.0
        self._opening_m: float | None = None

    def _should_fire(self, ctx: TickContext) -> bool:
        time = float(self.spec.time)
        return ctx.others_done if time >= 1.0 else ctx.tau >= time

    def objective(self, ctx: TickContext) -> Objective:
        """Nothing until fired; then the gripper command, done once the fingers settle."""
        if self.fired_at_s is None:
            if not self._should_fire(ctx):
                return Objective(label=self.label, kind="gripper")
            self.fired_at_s = ctx.elapsed_s
            self._width = self._width_ref = ctx.gripper_width_m
            by = self.spec.by
            if self.spec.state == "open" and by is not None:
                self._opening_m = min(ctx.gripper_width_m + float(by), MAX_OPENING_M)  # type: ignore[arg-type]
            self._still_since_s = ctx.elapsed_s
        alpha = ctx.dt_s / (WIDTH_FILTER_S + ctx.dt_s)
        self._width += alpha * (ctx.gripper_width_m - self._width)
        if abs(self._width - self._width_ref) > WIDTH_STILL_M:
            self._width_ref = self._width
            self._still_since_s = ctx.elapsed_s
        settled = (
            ctx.elapsed_s - self.fired_at_s >= ctx.settings.gripper_settle_s
            and ctx.elapsed_s - self._still_since_s >= STILL_FOR_S
        )
        return Objective(
            label=self.label,
            kind="gripper",
            done=settled,
            gripper=self.spec.state,
            gripper_width_m=self._opening_m,
        )


class GripperControl(ControllerBase):
    """Set the gripper to ``state`` at normalised subtask time ``time`` ∈ [0, 1]; an opening
    with ``by`` stops with the fingers that much further apart than they were when it fired
    (m; None: all the way)."""

    type: Literal["GripperControl"] = "GripperControl"
    state: Literal["open", "close"] = Field(description="'open' or 'close'")
    time: ScalarParam = Field(
        0.0,
        description="normalised step time in [0, 1] at which to act; 1: once every other "
        "objective of the step has converged",
    )
    by: ScalarParam | None = Field(
        None,
        description="opening only: how much further apart than they are the fingers stop "
        "(m); omit to open fully",
    )

    prompt = (
        '`state` is "open" or "close", applied at normalised step time `time` in [0, 1]; '
        "`time` 1 means once every other objective of the step has converged; an opening "
        "may give `by`, how much further apart than they are the fingers stop (a length: "
        "letting go among other objects, open just enough)"
    )
    order = 60
    quantities = field_quantities(
        time=FieldQuantity("fraction", frozenset({"scalar"})),
        by=FieldQuantity("length", frozenset({"scalar"})),
    )
    runtime = GripperController

    @model_validator(mode="after")
    def _time_in_range(self) -> GripperControl:
        if isinstance(self.time, float) and not 0.0 <= self.time <= 1.0:
            raise ValueError(f"time: normalised subtask time must be in [0, 1], got {self.time}")
        if isinstance(self.by, float) and not 0.0 < self.by <= MAX_OPENING_M:
            raise ValueError(
                f"by: an opening widens the fingers by more than 0 and at most "
                f"{MAX_OPENING_M} m, got {self.by}"
            )
        if self.by is not None and self.state != "open":
            raise ValueError("by: only an opening stops short; omit it when closing")
        return self

    def listing(self, show: FeatureShow) -> str:
        """``GripperControl(open at t = 0.00)`` or ``GripperControl(close once the others
        converge)``."""
        del show
        time = float(self.time)  # type: ignore[arg-type]
        when = "once the others converge" if time >= 1.0 else f"at t = {time:.2f}"
        if self.by is None:
            return f"GripperControl({self.state} {when})"
        by = f"{float(self.by) * 100:.1f} cm" if isinstance(self.by, float) else self.by
        return f"GripperControl({self.state} by {by} {when})"

    def plan(self, controller: GripperController, ctx: PlanContext) -> PlanHint:
        """The gripper action: the compiler's walk attaches or releases objects by it."""
        del controller, ctx
        return PlanHint(gripper=self.state)
