"""PosDMPSpiral and PosDMPLetter: learned in-plane trajectories reproduced by a DMP.

Both work in the plane ⟂ the axis ``a`` (read at the step's start), with in-plane basis
``(x_t, y_t)`` = the first two columns of :func:`common.lib.geometry.task_frame` of ``a``:

* ``PosDMPSpiral(k, a, r)``: the unit spiral demonstration (three counter-clockwise turns
  about ``a`` from the centre out to radius 1) scaled by ``r`` and centred on ``k``. Its demo
  frame maps onto ``(x_t, y_t)``.
* ``PosDMPLetter(k, a, l, h)``: the letter's pen path (unit height) scaled by ``h`` with its
  lower-left corner on ``k``; the letter's "up" is ``x_t`` and its "right" is ``−y_t``, so on
  a table (``a = world_z``) it reads upright from the robot's side, and on a board facing the
  robot (``a = −world_x``) "up" is world up.

At the step's start the DMP is rolled out over the step's duration from the control point's
current in-plane position to the scaled, placed goal, with the forcing term turned and scaled
by the same similarity (:mod:`common.lib.control.dmp`). Each tick the objective has two
translational rows (``x_t``, ``y_t``): rate = feed-forward velocity + ``k·`` in-plane error,
norm clipped to ``v_max``. Motion along ``a`` is not claimed: it is held, or left to a
ForceConstant. Done when τ ≥ 1 and the in-plane error is within tolerance.
"""

from __future__ import annotations

import numpy as np

from common.contracts.controllers import PosDMPLetter, PosDMPSpiral
from common.contracts.features import KeypointFeature
from common.lib.control.demos import fitted
from common.lib.control.dmp import Rollout, similarity
from common.lib.control.features import FeatureState
from common.lib.control.objective import Objective, TickContext
from common.lib.geometry import clip_norm, task_frame

LETTER_TO_PLANE = np.array([[0.0, 1.0], [-1.0, 0.0]])
"""Letter coordinates (u right, v up) → task-plane coordinates (x_t, y_t): x_t = v, y_t = −u."""


class PlanarDMPController:
    """Shared behaviour: a rollout in a plane, tracked by two in-plane rows."""

    def __init__(
        self,
        label: str,
        features: FeatureState,
        *,
        control: KeypointFeature,
        origin: np.ndarray,
        axis: np.ndarray,
        demo_name: str,
        transform: np.ndarray,
        duration_s: float,
    ) -> None:
        self.label = label
        self.control = control
        self.origin = origin
        self.plane = task_frame(axis)[:, :2]  # columns x_t, y_t
        primitive = fitted(demo_name)
        start = self.plane.T @ (features.point(control) - origin)
        goal = transform @ primitive.demo_goal
        self.rollout: Rollout = primitive.rollout(start, goal, duration_s, transform)
        self.duration_s = duration_s

    def path(self) -> np.ndarray:
        """The reference path (n×3, m, base frame) in the plane through the origin."""
        return self.origin + self.rollout.position @ self.plane.T

    def objective(self, ctx: TickContext) -> Objective:
        """Two in-plane translational rows: feed-forward + feedback toward the rollout."""
        features = ctx.features
        wanted, feed_forward = self.rollout.sample(ctx.elapsed_s)
        current = self.plane.T @ (features.point(self.control) - self.origin)
        errors = wanted - current
        gain = ctx.settings.position_gain_per_s
        rates = clip_norm(feed_forward + gain * errors, ctx.max_speed_mps)
        arm = features.lever_arm(self.control)
        complete = ctx.elapsed_s >= self.duration_s
        return Objective(
            label=self.label,
            kind="translational",
            rows=self.plane.T.copy(),
            rates=rates,
            errors=errors,
            done=complete and bool(np.linalg.norm(errors) <= ctx.settings.position_tolerance_m),
            complete=complete,
            lever_arm=np.zeros(3) if arm is None else arm,
        )


class PosDMPSpiralController(PlanarDMPController):
    """Grounded :class:`~common.contracts.controllers.PosDMPSpiral`."""

    def __init__(
        self, spec: PosDMPSpiral, label: str, features: FeatureState, duration_s: float
    ) -> None:
        self.spec = spec
        super().__init__(
            label,
            features,
            control=spec.control,
            origin=features.point(spec.center),
            axis=features.axis(spec.axis),
            demo_name="spiral",
            transform=similarity(np.eye(2), float(spec.radius)),
            duration_s=duration_s,
        )


class PosDMPLetterController(PlanarDMPController):
    """Grounded :class:`~common.contracts.controllers.PosDMPLetter`."""

    def __init__(
        self, spec: PosDMPLetter, label: str, features: FeatureState, duration_s: float
    ) -> None:
        self.spec = spec
        super().__init__(
            label,
            features,
            control=spec.control,
            origin=features.point(spec.origin),
            axis=features.axis(spec.axis),
            demo_name=f"letter_{spec.letter.upper()}",
            transform=similarity(LETTER_TO_PLANE, float(spec.height)),
            duration_s=duration_s,
        )
