"""The :class:`ControllerKind` record every controller module fills in, and what it speaks.

A controller kind bundles, for one ``type`` of Table II:

* ``schema`` — the pydantic class (the wire form, lifted or grounded);
* ``build`` — its run-time controller, ``build(spec, label, features, duration_s)``, whose
  ``objective(ctx)`` is called every tick (:class:`TaskController`);
* ``render`` — its line in the program listing, given a function that shows a feature with
  its grounded value (``"ball_body_center @ (0.512, -0.103, 0.031)"``);
* ``plan`` — its compile-time facts for the compiler's walk (:class:`PlanHint`: targets to
  keep in the workspace, where it drives its point, path length, turn, DMP peak speed, push
  force, gripper action), from the built controller and a :class:`PlanContext`;
* ``check`` — a sanity rule on grounded values (a message, or None when fine);
* ``quantities`` — the physical quantity and shapes a placeholder in each numeric field must
  be declared with (:class:`FieldQuantity`);
* ``prompt`` — the objective column of its row in the prompt's controller table; the first
  column (``PosAlign(control, reference, axis, offset)``) comes from the schema's fields;
* ``order`` — its row in Table II (the prompt table, ``CONTROLLER_TYPES`` and the union).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from common.lib.control.controllers.base import ControllerBase
from common.lib.control.features import FeatureBase, FeatureState, KeypointFeature, Reference
from common.lib.control.objective import GripperAction, Objective, TickContext

if TYPE_CHECKING:
    from common.contracts.skill import Quantity, Shape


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


FeatureShow = Callable[[FeatureBase], str]
"""Shows a feature in the program listing, with its grounded value if it has one."""


def relation(spec: Any, show: FeatureShow) -> str:
    """``eef_tcp → ball_body_center @ (…)``: a controlled feature and its reference."""
    return f"{spec.control} → {show(spec.reference)}"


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


@dataclass(frozen=True)
class FieldQuantity:
    """What a placeholder in a numeric field must be declared as.

    ``quantity`` None accepts any quantity (e.g. a letter); ``shapes`` the accepted shapes.
    """

    quantity: Quantity | None
    shapes: frozenset[Shape]


def no_problem(spec: Any) -> str | None:
    """The default sanity rule: every grounded value is fine."""
    del spec
    return None


ControllerFactory = Callable[[Any, str, FeatureState, float], TaskController]
"""``(spec, label, features, duration_s)`` → the run-time controller."""


@dataclass(frozen=True)
class ControllerKind:
    """One controller type of Table II, everything about it in one record (module doc)."""

    schema: type[ControllerBase]
    build: ControllerFactory
    render: Callable[[Any, FeatureShow], str]
    plan: Callable[[Any, Any, PlanContext], PlanHint]
    prompt: str
    order: int
    quantities: Mapping[str, FieldQuantity] = field(default_factory=dict)
    check: Callable[[Any], str | None] = no_problem

    def __post_init__(self) -> None:
        object.__setattr__(self, "quantities", MappingProxyType(dict(self.quantities)))

    @property
    def name(self) -> str:
        """The ``type`` literal, e.g. ``"PosAlign"``."""
        return str(self.schema.model_fields["type"].default)

    @property
    def fields(self) -> tuple[str, ...]:
        """The schema's fields other than ``type``, in order."""
        return tuple(name for name in self.schema.model_fields if name != "type")

    @property
    def signature(self) -> str:
        """``PosAlign(control, reference, axis, offset)``: the prompt table's first column."""
        return f"{self.name}({', '.join(self.fields)})"
