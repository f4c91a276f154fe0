"""The feature kinds of Table I, collected from the modules of this package.

Every module of :mod:`common.lib.control.features` defines one kind: a
:class:`~common.lib.control.features.base.FeatureBase` subclass that declares its ``order``
(:func:`common.lib.control.kinds.discover`); adding a kind is adding a module. Kinds are
ordered by ``order`` (their row in Table I).
"""

from __future__ import annotations

from types import MappingProxyType

from common.contracts.errors import SchemaError, did_you_mean
from common.lib.control.features.base import FeatureBase
from common.lib.control.kinds import discover

FeatureKind = type[FeatureBase]
"""A kind of Table I: its schema class, which declares how it is written and listed."""

KINDS: tuple[FeatureKind, ...] = tuple(
    discover("common.lib.control.features", FeatureBase, "kind", skip=("registry", "text"))
)
"""Every feature kind, in Table I order."""

FEATURES: MappingProxyType[str, FeatureKind] = MappingProxyType(
    {kind.kind_name(): kind for kind in KINDS}
)
"""``kind`` literal (``"along"``) → its schema class."""


def feature_kind(name: str) -> FeatureKind:
    """The kind named ``name`` (its ``kind`` literal); an unknown name lists the valid ones."""
    try:
        return FEATURES[name]
    except KeyError:
        raise SchemaError(f"unknown feature kind {name!r}" + did_you_mean(name, FEATURES)) from None
