"""Collecting vocabulary kinds: the kind classes the modules of a package define.

The controller and feature packages hold one module per kind; each such module defines one
schema class that declares its ``order`` (its row in the paper's table). :func:`discover`
imports every module of the package (except those named in ``skip``: the registry itself and
the modules that import it) and returns those classes, sorted by their ``order``. Adding a
kind is adding a module.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Iterable
from typing import Any

from common.contracts.base import Model
from common.contracts.errors import SchemaError


def discover(package: str, base: type[Model], tag: str, skip: Iterable[str]) -> list[Any]:
    """Every subclass of ``base`` that a module of ``package`` not in ``skip`` defines and that
    declares its own ``order``, by ``order``.

    A kind's name is the default of its ``tag`` field (its literal). Two kinds with one name
    or one order are a SchemaError naming them.
    """
    skipped = set(skip)
    module = importlib.import_module(package)
    kinds = []
    for info in pkgutil.iter_modules(module.__path__):
        if info.name not in skipped:
            name = f"{package}.{info.name}"
            kinds.extend(
                value
                for value in vars(importlib.import_module(name)).values()
                if isinstance(value, type)
                and issubclass(value, base)
                and value.__module__ == name
                and "order" in vars(value)
            )
    kinds.sort(key=lambda kind: kind.order)
    for what, values in (
        ("name", [kind.model_fields[tag].default for kind in kinds]),
        ("order", [kind.order for kind in kinds]),
    ):
        repeated = sorted({str(v) for v in values if values.count(v) > 1})
        if repeated:
            raise SchemaError(f"{package}: two kinds share the {what} {', '.join(repeated)}")
    return kinds
