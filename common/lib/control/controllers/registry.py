"""The controller types of Table II, collected from the modules of this package.

Every module of :mod:`common.lib.control.controllers` defines one controller type: a
:class:`~common.lib.control.controllers.base.ControllerBase` subclass that declares its
``order`` (:func:`common.lib.control.kinds.discover`); adding a controller is adding a
module. Types are ordered by ``order`` (their row in Table II), and so are
:data:`CONTROLLER_TYPES`, the :data:`Controller` union and the prompt's controller table.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Annotated, Union

from pydantic import Field

from common.contracts.errors import SchemaError, did_you_mean
from common.lib.control.controllers.base import ControllerBase
from common.lib.control.kinds import discover

ControllerKind = type[ControllerBase]
"""A controller type of Table II: its schema class, which declares everything about it."""

KINDS: tuple[ControllerKind, ...] = tuple(
    discover("common.lib.control.controllers", ControllerBase, "type", skip=("registry",))
)
"""Every controller type, in Table II order."""

CONTROLLERS: MappingProxyType[str, ControllerKind] = MappingProxyType(
    {kind.type_name(): kind for kind in KINDS}
)
"""``type`` name (``"PosAlign"``) → its schema class."""

CONTROLLER_TYPES: tuple[str, ...] = tuple(CONTROLLERS)
"""Every controller ``type``, in Table II order."""

Controller = Annotated[
    Union[KINDS],  # type: ignore[valid-type]  # noqa: UP007
    Field(discriminator="type"),
]
"""Any controller of Table II, discriminated by its ``type`` field."""


def controller_kind(type_name: str) -> ControllerKind:
    """The schema class of controller ``type_name``; an unknown type lists the valid ones."""
    try:
        return CONTROLLERS[type_name]
    except KeyError:
        raise SchemaError(
            f"unknown controller type {type_name!r}" + did_you_mean(type_name, CONTROLLERS)
        ) from None
