"""What a task-axis controller returns every tick, and what it is given to compute it.

An :class:`Objective` is a typed result — rows, desired rates, errors, done-ness — and never
a command: :func:`common.lib.control.composition.compose` turns a priority-ordered list of them
into one TCP twist, force subspace and gripper command.

Kinds and units (all rows are unit vectors in the robot base frame):

==============  =========================================  ==============  ==========
kind            rows                                       ``rates``       ``errors``
==============  =========================================  ==============  ==========
translational   directions of the controlled point's        m/s             m
                velocity (``lever_arm`` = point − TCP)
rotational      directions of the TCP angular velocity      rad/s           rad
force           directions along which the TCP pushes       0               N
                (``force_n`` = push along each row)
gripper         none (k = 0)                                —               —
==============  =========================================  ==============  ==========
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np

from common.lib.geometry import vector_norm

if TYPE_CHECKING:
    from common.lib.control.features import FeatureState
    from common.runtime.settings import ExecutorSettings

ObjectiveKind = Literal["translational", "rotational", "force", "gripper"]
GripperAction = Literal["open", "close"]

_NO_ROWS = np.zeros((0, 3))


@dataclass(frozen=True)
class Objective:
    """One controller's contribution in one tick (see the module table for units).

    ``done``: converged in the controller's own terms (error within tolerance, trajectory
    complete). ``complete``: a trajectory has reached its end (always True for set-point
    controllers); the step uses it to judge translational objectives whose error lies partly
    along a force-controlled direction (see :mod:`common.lib.control.step`).
    """

    label: str
    kind: ObjectiveKind
    rows: np.ndarray = field(default_factory=_NO_ROWS.copy)
    rates: np.ndarray = field(default_factory=lambda: np.zeros(0))
    errors: np.ndarray = field(default_factory=lambda: np.zeros(0))
    done: bool = False
    complete: bool = True
    lever_arm: np.ndarray = field(default_factory=lambda: np.zeros(3))
    force_n: np.ndarray = field(default_factory=lambda: np.zeros(0))
    gripper: GripperAction | None = None
    gripper_width_m: float | None = None
    """With ``gripper`` "open": how far apart the fingers stop (m; None: all the way)."""

    @property
    def error(self) -> float:
        """The size of the error: norm of ``errors`` (m, rad or N)."""
        return vector_norm(self.errors) if self.errors.size else 0.0


@dataclass(frozen=True)
class TickContext:
    """Everything a controller may read in one tick.

    ``elapsed_s`` is robot time since the step started; ``tau`` = elapsed / duration is the
    normalised subtask time (it exceeds 1 when a step runs long). ``wrench`` is the measured
    force (N) then torque (N·m) the environment exerts on the tool, base frame.
    ``others_done`` tells a gripper controller whether every non-gripper objective of the
    step has converged (used by ``GripperControl(time=1)``).
    """

    features: FeatureState
    settings: ExecutorSettings
    elapsed_s: float
    duration_s: float
    dt_s: float
    max_speed_mps: float
    max_angular_speed_radps: float
    wrench: np.ndarray = field(default_factory=lambda: np.zeros(6))
    gripper_width_m: float = 0.0
    holding: bool = False
    others_done: bool = False

    @property
    def tau(self) -> float:
        """Normalised subtask time elapsed / duration (≥ 0, may exceed 1)."""
        return self.elapsed_s / self.duration_s


def saturate(rates: np.ndarray, limit: float) -> np.ndarray:
    """Clip each desired rate to ``[-limit, limit]``."""
    return np.clip(rates, -limit, limit)


TrackingKind = Literal["translational", "rotational"]


def tracking(
    label: str,
    ctx: TickContext,
    kind: TrackingKind,
    *,
    rows: np.ndarray,
    rates: np.ndarray,
    errors: np.ndarray,
    complete: bool = True,
    lever_arm: np.ndarray | None = None,
) -> Objective:
    """A translational or rotational objective, done when ``complete`` and ``|errors|`` is
    within the position (m) or angle (rad) tolerance. ``lever_arm`` (translational only):
    the control point − TCP, m; None for a point on the TCP."""
    settings = ctx.settings
    tolerance = (
        settings.position_tolerance_m if kind == "translational" else settings.angle_tolerance_rad
    )
    return Objective(
        label=label,
        kind=kind,
        rows=rows,
        rates=rates,
        errors=errors,
        done=complete and bool(vector_norm(errors) <= tolerance),
        complete=complete,
        lever_arm=np.zeros(3) if lever_arm is None else lever_arm,
    )
