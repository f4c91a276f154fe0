"""AxisWaypoint(a1, a2, k, [φ_n]): AxisAlign through a sequence of angles (rotational).

The angle ``θ`` of the control axis ``a1`` is the signed angle (right-hand rule about ``k``)
that turns the reference ``a2`` onto ``a1``, both projected onto the plane ⟂ ``k``. ``θ``
follows a minimum-jerk profile from its value at the step's start through the angles (not
wrapped: ``[2π]`` is one full turn), tracked with an unwrapped measurement; one rotational
row ``k``; rate = feed-forward + ``k_r·`` error, clipped to ``±ω_max``. Done when τ ≥ 1 and
within tolerance of the last angle.

``k_r`` is ``ExecutorSettings.rotation_gain_per_s``; ``ω_max`` the envelope's angular limit.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from common.lib.control.controllers.base import (
    AngleListParam,
    ControllerBase,
    FeatureShow,
    FieldQuantity,
    axis_field,
    field_quantities,
    relation,
    require_items,
)
from common.lib.control.controllers.kind import PlanContext, PlanHint, ReferencedController
from common.lib.control.features import AxisText, FeatureState
from common.lib.control.notation import degrees
from common.lib.control.objective import Objective, TickContext, saturate, tracking
from common.lib.control.profile import PolylineProfile
from common.lib.geometry import signed_angle_about, wrap_angle


class AxisWaypointController(ReferencedController):
    """Grounded :class:`AxisWaypoint` (see the module docstring)."""

    spec: AxisWaypoint

    def __init__(
        self, spec: AxisWaypoint, label: str, features: FeatureState, duration_s: float
    ) -> None:
        super().__init__(spec, label, features)
        start = self._raw_angle(features)
        self._last_raw = start
        self._unwrapped = start
        angles = [[start], *([float(a)] for a in spec.angles)]
        self.profile = PolylineProfile(np.array(angles), duration_s)

    def _raw_angle(self, features: FeatureState) -> float:
        return signed_angle_about(
            self.reference.value(features),
            features.axis(self.spec.control),
            features.axis(self.spec.about),
        )

    def objective(self, ctx: TickContext) -> Objective:
        """The rotational objective for this tick (feed-forward + feedback)."""
        features = ctx.features
        raw = self._raw_angle(features)
        self._unwrapped += wrap_angle(raw - self._last_raw)
        self._last_raw = raw
        wanted, feed_forward = self.profile.sample(ctx.elapsed_s)
        errors = wanted - np.array([self._unwrapped])
        gain = ctx.settings.rotation_gain_per_s
        rates = saturate(feed_forward + gain * errors, ctx.max_angular_speed_radps)
        complete = ctx.elapsed_s >= self.profile.duration_s
        rows = features.axis(self.spec.about)[None, :]
        return tracking(
            self.label, ctx, "rotational", rows=rows, rates=rates, errors=errors, complete=complete
        )


class AxisWaypoint(ControllerBase):
    """Like AxisAlign through a sequence of angles (rad) about ``about`` (e.g. unscrewing)."""

    type: Literal["AxisWaypoint"] = "AxisWaypoint"
    control: AxisText = axis_field("the axis that is turned (an eef axis or a held object's)")
    reference: AxisText = axis_field("the axis the angles are measured from")
    about: AxisText = axis_field("the axis to turn about")
    angles: AngleListParam = Field(
        description="angles in order, rad, cumulative from the reference and not wrapped "
        "([6.283] is one full turn)"
    )

    prompt = (
        "as AxisAlign through the list `angles` (rad, cumulative from the reference, not "
        "wrapped: [6.283] is one full turn), e.g. turning a nut or a knob"
    )
    order = 40
    quantities = field_quantities(angles=FieldQuantity("angle", frozenset({"scalar_list"})))
    runtime = AxisWaypointController

    @model_validator(mode="after")
    def _non_empty(self) -> AxisWaypoint:
        require_items(self.angles, "angles: give at least one waypoint angle")
        return self

    def listing(self, show: FeatureShow) -> str:
        """``AxisWaypoint(eef_x → …, about eef_z, angles [28.6°, 57.3°])``."""
        angles = ", ".join(degrees(a) for a in self.angles)  # type: ignore[union-attr]
        return f"AxisWaypoint({relation(self, show)}, about {show(self.about)}, angles [{angles}])"

    def plan(self, controller: AxisWaypointController, ctx: PlanContext) -> PlanHint:
        """The turn is the angle profile's length (rad)."""
        del ctx
        return PlanHint(turn_rad=controller.profile.length)
