"""The controller library at run time: a grounded schema controller → its implementation.

The implementations are the run-time classes the controller types of
:mod:`common.lib.control.controllers` declare (one module per type); this module looks them
up by ``type``.
"""

from __future__ import annotations

from common.contracts.errors import SchemaError, ValidationFailedError
from common.lib.control.controllers.base import ControllerBase
from common.lib.control.controllers.kind import TaskController, evaluated_last
from common.lib.control.controllers.registry import controller_kind
from common.lib.control.features import FeatureBase, FeatureState

__all__ = [
    "TaskController",
    "build_controller",
    "controlled_features",
    "controller_label",
    "evaluated_last",
]


def controller_label(index: int, spec: ControllerBase) -> str:
    """The label of controller ``index`` (1-based, priority order) of a step: ``"1:PosAlign"``."""
    return f"{index}:{spec.type}"


def build_controller(
    spec: ControllerBase, label: str, features: FeatureState, duration_s: float
) -> TaskController:
    """Instantiate the run-time controller for a grounded ``spec`` at the step's start.

    ``duration_s`` is the step's nominal duration, over which trajectories are timed.
    """
    if not spec.is_grounded():
        raise ValidationFailedError(
            f"{label}: placeholders {', '.join(spec.placeholders())} are not assigned"
        )
    try:
        kind = controller_kind(spec.type)
    except SchemaError as exc:
        raise ValidationFailedError(f"{label}: no implementation: {exc.message}") from None
    return kind.runtime(spec, label, features, duration_s)


def controlled_features(spec: ControllerBase) -> tuple[FeatureBase, ...]:
    """The features a controller moves (its ``control`` field), if any."""
    control = getattr(spec, "control", None)
    return (control,) if isinstance(control, FeatureBase) else ()
