"""The controller kinds of Table II, collected from the modules of this package.

Every module of :mod:`common.lib.control.controllers` that defines ``KIND`` (a
:class:`~common.lib.control.controllers.kind.ControllerKind`) is one controller type
(:func:`common.lib.control.kinds.discover`); adding a controller is adding a module. Kinds
are ordered by ``KIND.order`` (their row in Table II), and so are :data:`CONTROLLER_TYPES`,
the :data:`Controller` union and the prompt's controller table.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Annotated, Union

from pydantic import Field

from common.contracts.errors import SchemaError, did_you_mean
from common.lib.control.controllers.base import ControllerBase
from common.lib.control.controllers.kind import ControllerKind
from common.lib.control.kinds import discover

KINDS: tuple[ControllerKind, ...] = tuple(
    discover("common.lib.control.controllers", skip=("registry",))
)
"""Every controller kind, in Table II order."""

CONTROLLERS: MappingProxyType[str, ControllerKind] = MappingProxyType(
    {kind.name: kind for kind in KINDS}
)
"""``type`` name (``"PosAlign"``) → its kind."""

CONTROLLER_TYPES: tuple[str, ...] = tuple(CONTROLLERS)
"""Every controller ``type``, in Table II order."""

Controller = Annotated[
    Union[tuple(kind.schema for kind in KINDS)],  # type: ignore[valid-type]  # noqa: UP007
    Field(discriminator="type"),
]
"""Any controller of Table II, discriminated by its ``type`` field."""


def controller_kind(type_name: str) -> ControllerKind:
    """The kind of controller ``type_name``; an unknown type lists the valid ones."""
    try:
        return CONTROLLERS[type_name]
    except KeyError:
        raise SchemaError(
            f"unknown controller type {type_name!r}" + did_you_mean(type_name, CONTROLLERS)
        ) from None


def kind_of(spec: ControllerBase) -> ControllerKind:
    """The kind of a controller (by its ``type``)."""
    return controller_kind(spec.type)
