"""AxisAlign and AxisWaypoint: rotational objectives on a controlled axis.

Notation: ``a1`` the control axis (an eef axis or an axis of a held object: it turns with the
TCP, ``ȧ1 = ω × a1``), ``a2`` the reference axis, ``k`` the axis to rotate about. The angle
of ``a1`` is ``θ`` = the signed angle (right-hand rule about ``k``) that turns ``a2`` onto
``a1``, both projected onto the plane ⟂ ``k`` (:func:`common.lib.geometry.signed_angle_about`).

* ``AxisAlign(a1, a2, k, φ)``: one rotational row ``k``; error ``e = wrap(φ − θ)`` (rad);
  rate ``clip(k_r·e, ±ω_max)``. The controlled axis meets ``a2`` turned by ``φ`` about ``k``.
* ``AxisAlign(a1, a2)`` without ``k`` (full alignment; ``φ`` must be 0): the rotation vector
  ``w`` that turns ``a1`` onto ``a2`` is driven to zero in the two directions ⟂ ``a1``
  (rows: task-frame x, y of ``a1``); rotation about ``a1`` itself stays free. Antiparallel
  axes turn about task-frame x of ``a1``.
* ``AxisWaypoint(a1, a2, k, [φ_n])``: ``θ`` follows a minimum-jerk profile from its value at
  the step's start through the angles (not wrapped: ``[2π]`` is one full turn), tracked with
  an unwrapped measurement; rate = feed-forward + ``k_r·`` error. Done when τ ≥ 1 and within
  tolerance of the last angle.

``k_r`` is ``ExecutorSettings.rotation_gain_per_s``; ``ω_max`` the envelope's angular limit.
"""

from __future__ import annotations

import numpy as np

from common.contracts.controllers import AxisAlign, AxisWaypoint
from common.contracts.errors import ValidationFailedError
from common.lib.control.features import FeatureState, Reference
from common.lib.control.objective import Objective, TickContext, saturate
from common.lib.control.profile import PolylineProfile
from common.lib.geometry import (
    clip_norm,
    cross,
    rotation_about,
    signed_angle_about,
    task_frame,
    wrap_angle,
)


def alignment_rotvec(control: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Rotation vector (rad) of the shortest rotation that turns ``control`` onto ``reference``."""
    axis = cross(control, reference)
    sine, cosine = float(np.linalg.norm(axis)), float(control @ reference)
    angle = float(np.arctan2(sine, cosine))
    if sine < 1e-9:
        if cosine > 0.0:
            return np.zeros(3)
        return task_frame(control)[:, 0] * angle
    return axis / sine * angle


class AxisAlignController:
    """Grounded :class:`~common.contracts.controllers.AxisAlign` (see the module docstring)."""

    def __init__(self, spec: AxisAlign, label: str, features: FeatureState) -> None:
        if spec.about is None and float(spec.angle) != 0.0:
            raise ValidationFailedError(
                f"{label}: AxisAlign without 'about' aligns the axes fully, so angle must be 0 "
                f"(got {spec.angle} rad); give an 'about' axis to keep an angle"
            )
        self.spec = spec
        self.label = label
        self.reference = Reference(features, spec.reference)

    def objective(self, ctx: TickContext) -> Objective:
        """The rotational objective for this tick."""
        features = ctx.features
        control = features.axis(self.spec.control)
        reference = self.reference.value(features)
        gain = ctx.settings.rotation_gain_per_s
        if self.spec.about is None:
            rows = task_frame(control)[:, :2].T
            errors = rows @ alignment_rotvec(control, reference)
            rates = clip_norm(gain * errors, ctx.max_angular_speed_radps)
        else:
            about = features.axis(self.spec.about)
            target = rotation_about(about, float(self.spec.angle)) @ reference
            rows = about[None, :]
            errors = np.array([signed_angle_about(control, target, about)])
            rates = saturate(gain * errors, ctx.max_angular_speed_radps)
        return Objective(
            label=self.label,
            kind="rotational",
            rows=rows,
            rates=rates,
            errors=errors,
            done=bool(np.linalg.norm(errors) <= ctx.settings.angle_tolerance_rad),
        )


class AxisWaypointController:
    """Grounded :class:`~common.contracts.controllers.AxisWaypoint` (see the module docstring)."""

    def __init__(
        self, spec: AxisWaypoint, label: str, features: FeatureState, duration_s: float
    ) -> None:
        self.spec = spec
        self.label = label
        self.reference = Reference(features, spec.reference)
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
        return Objective(
            label=self.label,
            kind="rotational",
            rows=features.axis(self.spec.about)[None, :],
            rates=rates,
            errors=errors,
            done=complete and bool(abs(errors[0]) <= ctx.settings.angle_tolerance_rad),
            complete=complete,
        )
