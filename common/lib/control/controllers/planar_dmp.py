"""What PosDMPSpiral and PosDMPLetter share: a learned trajectory in a plane, by DMP.

Both work in the plane ⟂ the axis ``a`` (read at the step's start), with in-plane basis
``(x_t, y_t)`` = the first two columns of :func:`common.lib.control.frames.task_frame` of
``a``. At the step's start the DMP is rolled out over the step's duration from the control
point's current in-plane position to the scaled, placed goal, with the forcing term turned and
scaled by the same similarity (:mod:`common.lib.control.dmp`). Each tick the objective has two
translational rows (``x_t``, ``y_t``): rate = feed-forward velocity + ``k·`` in-plane error,
norm clipped to ``v_max``. Motion along ``a`` is not claimed: it is held, or left to a
ForceConstant. Done when τ ≥ 1 and the in-plane error is within tolerance.

This module holds no controller type of its own: :class:`PlanarDMP` is the schema base both
share (their compile-time facts and size check), :class:`PlanarDMPController` the run-time
base.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from common.lib.control.controllers.base import ControllerBase
from common.lib.control.controllers.kind import PlanContext, PlanHint
from common.lib.control.demos import fitted
from common.lib.control.dmp import Rollout
from common.lib.control.features import FeatureState, KeypointFeature
from common.lib.control.frames import task_frame
from common.lib.control.objective import Objective, TickContext, tracking
from common.lib.geometry import clip_norm


class PlanarDMPController:
    """A rollout in a plane, tracked by two in-plane rows.

    Subclasses say where the trajectory goes (:meth:`placement`); ``spec`` has ``control``
    and ``axis``.
    """

    def __init__(self, spec: Any, label: str, features: FeatureState, duration_s: float) -> None:
        self.spec = spec
        self.label = label
        self.control: KeypointFeature = spec.control
        origin, demo_name, transform = self.placement(spec)
        self.origin = features.point(origin)
        self.plane = task_frame(features.axis(spec.axis))[:, :2]  # columns x_t, y_t
        primitive = fitted(demo_name)
        start = self.plane.T @ (features.point(self.control) - self.origin)
        goal = transform @ primitive.demo_goal
        self.rollout: Rollout = primitive.rollout(start, goal, duration_s, transform)
        self.duration_s = duration_s

    def placement(self, spec: Any) -> tuple[KeypointFeature, str, np.ndarray]:
        """(origin keypoint, demonstration name, 2×2 demo → plane similarity)."""
        raise NotImplementedError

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
        return tracking(
            self.label,
            ctx,
            "translational",
            rows=self.plane.T.copy(),
            rates=rates,
            errors=errors,
            lever_arm=arm,
            complete=complete,
        )


class PlanarDMP(ControllerBase):
    """The schema side both share: the path's facts for the compiler, a positive size.

    Subclasses name their size field (m, > 0) in ``size_field`` and have ``control`` and
    ``axis`` fields; this class adds no field (each subclass's fields keep their order).
    """

    size_field: ClassVar[str]
    """The field that scales the path (``radius``, ``height``)."""

    def plan(self, controller: PlanarDMPController, ctx: PlanContext) -> PlanHint:
        """Every point of the path is a target; its length and peak speed (1 s duration)."""
        del ctx
        path = controller.path()
        segments = np.linalg.norm(np.diff(path, axis=0), axis=1)
        speeds = np.linalg.norm(controller.rollout.velocity, axis=1)
        return PlanHint(
            targets=path, path_m=float(segments.sum()), peak_speed_mps=float(speeds.max())
        )

    def check(self) -> str | None:
        """The path needs a positive size."""
        size = getattr(self, self.size_field)
        return f"{self.size_field} must be > 0 m, got {size}" if float(size) <= 0.0 else None
