"""Collecting vocabulary kinds: the ``KIND`` of every module of a package.

The controller and feature packages hold one module per kind; each such module defines
``KIND``. :func:`discover` imports every module of the package (except those named in
``skip``: the registry itself and the modules that import it) and returns the ``KIND``s it
finds, sorted by their ``order``. Adding a kind is adding a module.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Iterable
from typing import Any

from common.contracts.errors import SchemaError


def discover(package: str, skip: Iterable[str]) -> list[Any]:
    """The ``KIND`` of every module of ``package`` not in ``skip``, by ``order``.

    Two kinds with one name or one order are a SchemaError naming them.
    """
    skipped = set(skip)
    module = importlib.import_module(package)
    kinds = []
    for info in pkgutil.iter_modules(module.__path__):
        if info.name not in skipped:
            kind = getattr(importlib.import_module(f"{package}.{info.name}"), "KIND", None)
            if kind is not None:
                kinds.append(kind)
    kinds.sort(key=lambda kind: kind.order)
    for attribute in ("name", "order"):
        values = [getattr(kind, attribute) for kind in kinds]
        repeated = sorted({str(v) for v in values if values.count(v) > 1})
        if repeated:
            raise SchemaError(f"{package}: two kinds share the {attribute} {', '.join(repeated)}")
    return kinds
