"""What a controller type speaks to the executor and the compiler.

* :class:`TaskController` — the run-time controller's protocol: one objective per tick;
  :class:`ReferencedController`, the start of every "control relative to reference" one;
* :class:`PlanContext` and :class:`PlanHint` — what its compile-time rule reads and returns.

The type itself (schema, run-time class, listing, plan, prompt row, order) is its schema
class (:class:`~common.lib.control.controllers.base.ControllerBase`, with what its
declarations speak: ``FeatureShow``, ``relation``, ``FieldQuantity``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from common.lib.control.features import FeatureBase, FeatureState, KeypointFeature, Reference
from common.lib.control.objective import GripperAction, Objective, TickContext


class TaskController(Protocol):
    """A grounded controller at run time: one objective per tick.

    A controller with a true ``after_others`` attribute reads ``TickContext.others_done``;
    the step evaluates it after every other controller (see :func:`evaluated_last`).
    """

    label: str

    def objective(self, ctx: TickContext) -> Objective:
        """This tick's objective."""
        ...


def evaluated_last(controller: TaskController) -> bool:
    """True for a controller that waits on the others (e.g. ``GripperControl(time=1)``)."""
    return bool(getattr(controller, "after_others", False))


class ReferencedController:
    """The start every "control relative to reference" controller shares.

    The reference is read live, or once now if it moves with the robot
    (:class:`~common.lib.control.features.Reference`). ``duration_s`` is the step's nominal
    duration; a set-point controller (no trajectory) ignores it.
    """

    def __init__(
        self, spec: Any, label: str, features: FeatureState, duration_s: float = 0.0
    ) -> None:
        del duration_s  # a set-point has no timing; a trajectory subclass uses it itself
        self.spec = spec
        self.label = label
        self.reference = Reference(features, spec.reference)


@dataclass(frozen=True)
class PlanContext:
    """What a controller's plan rule may read at compile time.

    ``tcp_known``: whether the TCP estimate is known (the grounding had ``eef_tcp``).
    ``unknown_path_m`` is the travel to assume for a path whose start is unknown (m) and
    ``assumed_turn_rad`` the rotation to assume for an alignment (rad).
    """

    features: FeatureState
    tcp_known: bool
    unknown_path_m: float
    assumed_turn_rad: float

    def checkable(self, *features: FeatureBase | None) -> bool:
        """True when targets relative to ``features`` can be checked against the workspace:
        the TCP estimate is known, or none of them moves with the robot."""
        return self.tcp_known or all(
            f is None or not self.features.moves_with_robot(f) for f in features
        )

    def start_known(self, control: KeypointFeature) -> bool:
        """True when the start of ``control`` is known (it is not the unknown TCP)."""
        return self.tcp_known or str(control) != "eef_tcp"


def _no_targets() -> np.ndarray:
    return np.zeros((0, 3))


@dataclass(frozen=True)
class PlanHint:
    """One grounded controller's compile-time facts (m, rad, N; base frame).

    ``targets`` (k×3) are checked against the workspace box. ``end`` is where the control
    point is driven: wholly, or, with ``end_along`` (a unit axis), only along that axis.
    ``path_m``/``turn_rad`` are the travel and rotation the controller knows it makes;
    ``peak_speed_mps`` is a trajectory's peak speed over a 1 s duration; ``force_n`` the size
    of a commanded push; ``gripper`` a gripper action.
    """

    targets: np.ndarray = field(default_factory=_no_targets)
    end: np.ndarray | None = None
    end_along: np.ndarray | None = None
    path_m: float = 0.0
    turn_rad: float = 0.0
    peak_speed_mps: float | None = None
    force_n: float | None = None
    gripper: GripperAction | None = None

    def reached(self, current: np.ndarray) -> np.ndarray:
        """Where the control point ends when it starts at ``current`` (requires ``end``)."""
        assert self.end is not None
        if self.end_along is None:
            return self.end
        axis = self.end_along
        return current + axis * float(axis @ (self.end - current))


ControllerFactory = Callable[[Any, str, FeatureState, float], TaskController]
"""``(spec, label, features, duration_s)`` → the run-time controller."""
