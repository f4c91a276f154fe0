"""ForceConstant: push with a constant force along an axis (a force row).

``ForceConstant(a, f)``: the TCP pushes on the environment with ``f`` newtons along ``a``
(``ForceConstant(-world_z, 5)`` presses down with 5 N). A negative ``f`` pushes along ``-a``.
That direction leaves motion control (see :mod:`common.lib.control.composition`).

The measured push is ``−wrench_force · a``: the wrist sensor reports the force the environment
exerts on the tool, which opposes the push (pressing down with 5 N reads about +5 N in z).
Error ``e = f − push`` (N); converged when ``|e| ≤ ExecutorSettings.force_tolerance_n``.
"""

from __future__ import annotations

import numpy as np

from common.contracts.controllers import ForceConstant
from common.lib.control.features import FeatureState
from common.lib.control.objective import Objective, TickContext


def measured_push(wrench: np.ndarray, direction: np.ndarray) -> float:
    """Force (N) with which the tool pushes along ``direction``, from the measured wrench."""
    return float(-np.asarray(wrench[:3], dtype=float) @ direction)


class ForceConstantController:
    """Grounded :class:`~common.contracts.controllers.ForceConstant`."""

    def __init__(self, spec: ForceConstant, label: str, features: FeatureState) -> None:
        del features  # the axis is read every tick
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
