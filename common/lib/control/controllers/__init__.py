"""The controller vocabulary (Table II): one module per controller type, as mink has one per task.

Each controller module (``pos_align``, ``pos_waypoint``, ``axis_align``, ``axis_waypoint``,
``force_constant``, ``gripper_control``, ``pos_dmp_spiral``, ``pos_dmp_letter``) holds one
typed schema class and its run-time controller (one objective per tick). The schema class is
the wire form, with its field units, and declares everything else about its type: its
run-time class, its line in the program listing, its compile-time facts for the compiler's
walk and safety checks, its placeholder quantities and its row of the prompt's controller
table (:class:`~.base.ControllerBase`). :mod:`.registry` collects them; adding a controller
is adding a module (and its tests).

* :mod:`.base` — ``ControllerBase``, parameter placeholders, field helpers, what a type's
  declarations speak (``FieldQuantity``, ``FeatureShow``, ``relation``)
* :mod:`.kind` — ``PlanHint``/``PlanContext``, the ``TaskController`` protocol and
  ``ReferencedController``
* :mod:`.planar_dmp` — what the two DMP controllers share
* :mod:`.registry` — ``CONTROLLERS``, ``CONTROLLER_TYPES``, the ``Controller`` union,
  ``controller_kind``

Layers: :mod:`common.contracts.controllers` re-exports this package (its ``__all__``), and
``common.contracts.skill``/``program`` take the ``Controller`` union from it — the wire
contracts import the controller vocabulary (stated exception to "contracts import nothing
from lib"). This package imports from contracts only ``base`` and ``errors`` (``skill`` under
``TYPE_CHECKING``), and from lib the control modules (features, objective, frames, profile,
dmp, demos, kinds) and geometry, none of which imports ``skill`` or ``program``: no cycle.
"""

from common.lib.control.controllers.axis_align import AxisAlign
from common.lib.control.controllers.axis_waypoint import AxisWaypoint
from common.lib.control.controllers.base import (
    PLACEHOLDER_PATTERN,
    AngleListParam,
    ControllerBase,
    LetterParam,
    OffsetListParam,
    OffsetParam,
    Placeholder,
    ScalarParam,
    VectorParam,
    is_placeholder,
    placeholder_name,
)
from common.lib.control.controllers.force_constant import ForceConstant
from common.lib.control.controllers.gripper_control import GripperControl
from common.lib.control.controllers.kind import PlanContext, PlanHint
from common.lib.control.controllers.pos_align import PosAlign
from common.lib.control.controllers.pos_dmp_letter import PosDMPLetter
from common.lib.control.controllers.pos_dmp_spiral import PosDMPSpiral
from common.lib.control.controllers.pos_waypoint import PosWaypoint
from common.lib.control.controllers.registry import (
    CONTROLLER_TYPES,
    CONTROLLERS,
    KINDS,
    Controller,
    ControllerKind,
    controller_kind,
)

__all__ = [
    "CONTROLLERS",
    "CONTROLLER_TYPES",
    "KINDS",
    "PLACEHOLDER_PATTERN",
    "AngleListParam",
    "AxisAlign",
    "AxisWaypoint",
    "Controller",
    "ControllerBase",
    "ControllerKind",
    "ForceConstant",
    "GripperControl",
    "LetterParam",
    "OffsetListParam",
    "OffsetParam",
    "Placeholder",
    "PlanContext",
    "PlanHint",
    "PosAlign",
    "PosDMPLetter",
    "PosDMPSpiral",
    "PosWaypoint",
    "ScalarParam",
    "VectorParam",
    "controller_kind",
    "is_placeholder",
    "placeholder_name",
]
