"""The controller library: schema controller (Table II) → its run-time implementation."""

from __future__ import annotations

from collections.abc import Callable
from types import MappingProxyType
from typing import Any, Protocol

from common.contracts.controllers import (
    CONTROLLER_TYPES,
    AxisAlign,
    AxisWaypoint,
    ControllerBase,
    ForceConstant,
    GripperControl,
    PosAlign,
    PosDMPLetter,
    PosDMPSpiral,
    PosWaypoint,
)
from common.contracts.errors import ValidationFailedError
from common.contracts.features import FeatureBase
from common.lib.control.features import FeatureState
from common.lib.control.force import ForceConstantController
from common.lib.control.gripper import GripperController
from common.lib.control.objective import Objective, TickContext
from common.lib.control.orientation import AxisAlignController, AxisWaypointController
from common.lib.control.position import PosAlignController, PosWaypointController
from common.lib.control.shapes import PosDMPLetterController, PosDMPSpiralController


class TaskController(Protocol):
    """A grounded controller at run time: one objective per tick."""

    label: str

    def objective(self, ctx: TickContext) -> Objective:
        """This tick's objective."""
        ...


_Factory = Callable[[Any, str, FeatureState, float], TaskController]
_FACTORIES: MappingProxyType[type, _Factory] = MappingProxyType(
    {
        PosAlign: lambda spec, label, features, _: PosAlignController(spec, label, features),
        PosWaypoint: PosWaypointController,
        AxisAlign: lambda spec, label, features, _: AxisAlignController(spec, label, features),
        AxisWaypoint: AxisWaypointController,
        ForceConstant: lambda spec, label, features, _: ForceConstantController(
            spec, label, features
        ),
        GripperControl: lambda spec, label, features, _: GripperController(spec, label, features),
        PosDMPSpiral: PosDMPSpiralController,
        PosDMPLetter: PosDMPLetterController,
    }
)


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
    factory = _FACTORIES.get(type(spec))
    if factory is not None:
        return factory(spec, label, features, duration_s)
    raise ValidationFailedError(
        f"{label}: no implementation for controller type {spec.type!r}; valid: "
        + ", ".join(CONTROLLER_TYPES)
    )


def controlled_features(spec: ControllerBase) -> tuple[FeatureBase, ...]:
    """The features a controller moves (its ``control`` field), if any."""
    control = getattr(spec, "control", None)
    return (control,) if isinstance(control, FeatureBase) else ()
