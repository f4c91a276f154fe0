"""The feature kinds of Table I, collected from the modules of this package.

Every module of :mod:`common.lib.control.features` that defines ``KIND`` (a
:class:`~common.lib.control.features.base.FeatureKind`) is one kind
(:func:`common.lib.control.kinds.discover`); adding a kind is adding a module. Kinds are
ordered by ``KIND.order`` (their row in Table I).
"""

from __future__ import annotations

from types import MappingProxyType

from common.contracts.errors import SchemaError, did_you_mean
from common.lib.control.features.base import FeatureKind
from common.lib.control.kinds import discover

KINDS: tuple[FeatureKind, ...] = tuple(
    discover("common.lib.control.features", skip=("registry", "text"))
)
"""Every feature kind, in Table I order."""

FEATURES: MappingProxyType[str, FeatureKind] = MappingProxyType({k.name: k for k in KINDS})
"""``kind`` literal (``"along"``) → its kind."""


def feature_kind(name: str) -> FeatureKind:
    """The kind named ``name`` (its ``kind`` literal); an unknown name lists the valid ones."""
    try:
        return FEATURES[name]
    except KeyError:
        raise SchemaError(f"unknown feature kind {name!r}" + did_you_mean(name, FEATURES)) from None
