"""The controller vocabulary (Table II): one module per controller type, as mink has one per task.

Each controller module (``pos_align``, ``pos_waypoint``, ``axis_align``, ``axis_waypoint``,
``force_constant``, ``gripper_control``, ``pos_dmp_spiral``, ``pos_dmp_letter``) holds, in
one place: the pydantic schema (the wire form, with its field units), its run-time controller
(one objective per tick), its line in the program listing, its compile-time facts for the
compiler's walk and safety checks, its placeholder quantities and its row of the prompt's
controller table, bundled as ``KIND`` (:class:`~.kind.ControllerKind`). :mod:`.registry`
collects them; adding a controller is adding a module (and its tests).

* :mod:`.base` — ``ControllerBase``, parameter placeholders, field helpers
* :mod:`.kind` — the ``ControllerKind`` record, ``PlanHint``/``PlanContext``, the
  ``TaskController`` protocol
* :mod:`.planar_dmp` — what the two DMP controllers share
* :mod:`.registry` — ``CONTROLLERS``, ``CONTROLLER_TYPES``, the ``Controller`` union,
  ``controller_kind``

Layers: :mod:`common.contracts.controllers` re-exports this package, and
``common.contracts.skill``/``program`` take the ``Controller`` union from it — the wire
contracts import the controller vocabulary (stated exception to "contracts import nothing
from lib"). This package imports from contracts only ``base`` and ``errors`` (``skill`` under
``TYPE_CHECKING``), and from lib the control modules (features, objective, frames, profile,
dmp, demos) and geometry, none of which imports ``skill`` or ``program``: no cycle.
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
from common.lib.control.controllers.kind import ControllerKind, PlanContext, PlanHint
from common.lib.control.controllers.pos_align import PosAlign
from common.lib.control.controllers.pos_dmp_letter import PosDMPLetter
from common.lib.control.controllers.pos_dmp_spiral import PosDMPSpiral
from common.lib.control.controllers.pos_waypoint import PosWaypoint
from common.lib.control.controllers.registry import (
    CONTROLLER_TYPES,
    CONTROLLERS,
    KINDS,
    Controller,
    controller_kind,
    kind_of,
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
    "kind_of",
    "placeholder_name",
]
