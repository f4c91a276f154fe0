"""AxisAlign(a1, a2, k, φ): turn about ``k`` until ``a1`` meets ``a2`` turned by ``φ``.

Notation: ``a1`` the control axis (an eef axis or an axis of a held object: it turns with the
TCP, ``ȧ1 = ω × a1``), ``a2`` the reference axis, ``k`` the axis to rotate about.

* With ``k``: one rotational row ``k``; the target is ``a2`` turned by ``φ`` about ``k``;
  error ``e`` = the signed angle (right-hand rule about ``k``) that turns ``a1`` onto it,
  both projected onto the plane ⟂ ``k`` (:func:`common.lib.geometry.signed_angle_about`),
  in rad; rate ``clip(k_r·e, ±ω_max)``.
* Without ``k`` (full alignment; ``φ`` must be 0): the rotation vector ``w`` that turns
  ``a1`` onto ``a2`` is driven to zero in the two directions ⟂ ``a1`` (rows: task-frame x, y
  of ``a1``, :func:`common.lib.control.frames.plane_basis`); rotation about ``a1`` itself
  stays free. Antiparallel axes turn about task-frame x of ``a1``.

``k_r`` is ``ExecutorSettings.rotation_gain_per_s``; ``ω_max`` the envelope's angular limit.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from common.contracts.errors import ValidationFailedError
from common.lib.control.controllers.base import (
    ControllerBase,
    FeatureShow,
    FieldQuantity,
    ScalarParam,
    axis_field,
    field_quantities,
    relation,
)
from common.lib.control.controllers.kind import PlanContext, PlanHint, ReferencedController
from common.lib.control.features import AxisText, FeatureState
from common.lib.control.frames import plane_basis, task_frame
from common.lib.control.notation import degrees
from common.lib.control.objective import Objective, TickContext, saturate, tracking
from common.lib.geometry import clip_norm, cross, rotation_about, signed_angle_about, vector_norm


def alignment_rotvec(control: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Rotation vector (rad) of the shortest rotation that turns ``control`` onto ``reference``."""
    axis = cross(control, reference)
    sine, cosine = vector_norm(axis), float(control @ reference)
    angle = float(np.arctan2(sine, cosine))
    if sine < 1e-9:
        if cosine > 0.0:
            return np.zeros(3)
        return task_frame(control)[:, 0] * angle
    return axis / sine * angle


SIGN_CONVENTION = (
    "Angles turn by the right-hand rule about `about`: about `world_z`, a positive angle is "
    "counter-clockwise seen from above."
)
"""The sign of AxisAlign's and AxisWaypoint's angles, as the prompts state it."""


class AxisAlignController(ReferencedController):
    """Grounded :class:`AxisAlign` (see the module docstring)."""

    spec: AxisAlign

    def __init__(
        self, spec: AxisAlign, label: str, features: FeatureState, duration_s: float = 0.0
    ) -> None:
        if spec.about is None and float(spec.angle) != 0.0:
            raise ValidationFailedError(
                f"{label}: AxisAlign without 'about' aligns the axes fully, so angle must be 0 "
                f"(got {spec.angle} rad); give an 'about' axis to keep an angle"
            )
        super().__init__(spec, label, features, duration_s)

    def objective(self, ctx: TickContext) -> Objective:
        """The rotational objective for this tick."""
        features = ctx.features
        control = features.axis(self.spec.control)
        reference = self.reference.value(features)
        gain = ctx.settings.rotation_gain_per_s
        if self.spec.about is None:
            rows = plane_basis(control)
            errors = rows @ alignment_rotvec(control, reference)
            rates = clip_norm(gain * errors, ctx.max_angular_speed_radps)
        else:
            about = features.axis(self.spec.about)
            target = rotation_about(about, float(self.spec.angle)) @ reference
            rows = about[None, :]
            errors = np.array([signed_angle_about(control, target, about)])
            rates = saturate(gain * errors, ctx.max_angular_speed_radps)
        return tracking(self.label, ctx, "rotational", rows=rows, rates=rates, errors=errors)


class AxisAlign(ControllerBase):
    """Rotate about ``about`` until ``control`` meets ``reference`` turned by ``angle`` (rad).

    Without ``about``, full alignment of ``control`` with ``reference`` (two rotational rows).
    """

    type: Literal["AxisAlign"] = "AxisAlign"
    control: AxisText = axis_field("the axis that is turned (an eef axis or a held object's)")
    reference: AxisText = axis_field("the axis it is aligned with")
    about: AxisText | None = axis_field("the axis to turn about; none: full alignment", None)
    angle: ScalarParam = Field(
        0.0, description="rad, right-hand rule about `about`; 0 without `about`"
    )

    prompt = (
        "rotational: turn about the axis `about` until the axis `control` meets the axis "
        "`reference` turned by `angle` (rad). Without `about`: align `control` fully with "
        "`reference` (`angle` 0), e.g. `AxisAlign(eef_z, -world_z)` points the gripper straight "
        "down"
    )
    order = 30
    quantities = field_quantities(angle=FieldQuantity("angle", frozenset({"scalar"})))
    runtime = AxisAlignController

    def listing(self, show: FeatureShow) -> str:
        """``AxisAlign(eef_z → -world_z @ (…), full alignment)`` or ``…, about …, angle 32.0°)``."""
        if self.about is None:
            return f"AxisAlign({relation(self, show)}, full alignment)"
        return (
            f"AxisAlign({relation(self, show)}, about {show(self.about)}, "
            f"angle {degrees(float(self.angle))})"  # type: ignore[arg-type]
        )

    def plan(self, controller: AxisAlignController, ctx: PlanContext) -> PlanHint:
        """An alignment's turn is not known before it runs: the context's assumed turn."""
        del controller
        return PlanHint(turn_rad=ctx.assumed_turn_rad)
