"""The feature vocabulary (Table I): one module per feature kind, the parser, run-time values.

Each kind module (``eef_tcp``, ``object_keypoint``, ``eef_axis``, ``world_axis``,
``surface_normal``, ``edge_tangent``, ``along``, ``crossprod``, ``negated``) holds, in one
place: the kind's schema class (a frozen pydantic model, printed in its textual form), which
declares its role (where its value comes from, :mod:`.base`), its run-time value rule
(``current``), for derived kinds its compile-time rule (``derive``), its syntax, its
parse-error hint and its row of the prompt's feature table. :mod:`.registry` collects the
kinds; adding a kind is adding a module (and its tests).

* :mod:`.base` — the schema base, roles, syntax forms, prompt rows
* :mod:`.text` — ``parse_feature``/``parse_keypoint``/``parse_axis`` and the field types
  ``KeypointText``/``AxisText``/``FeatureText``
* :mod:`.state` — :class:`FeatureState` (values at run time, attachment) and ``Reference``

Why here and not in ``common/contracts``: a kind is defined as much by how its value is
obtained and moves (controller knowledge, numpy) as by its text, and keeping both in one
module is what makes a kind one module. The wire vocabulary still reads from
:mod:`common.contracts.features`, which re-exports this package: contracts import the
feature vocabulary from here, and this package imports from contracts only ``base`` and
``errors`` (``program`` and ``grounding`` under ``TYPE_CHECKING``), so there is no cycle.
"""

from common.lib.control.features.along import MIN_ALONG_M, Along
from common.lib.control.features.base import (
    AxisFeature,
    Feature,
    FeatureBase,
    FeatureRole,
    KeypointFeature,
)
from common.lib.control.features.crossprod import CrossProd
from common.lib.control.features.edge_tangent import EdgeTangent
from common.lib.control.features.eef_axis import EefAxis
from common.lib.control.features.eef_tcp import EefTcp
from common.lib.control.features.negated import Negated
from common.lib.control.features.object_keypoint import ObjectKeypoint
from common.lib.control.features.registry import FEATURES, KINDS, FeatureKind, feature_kind
from common.lib.control.features.state import AttachMode, FeatureState, Reference
from common.lib.control.features.surface_normal import SurfaceNormal
from common.lib.control.features.text import (
    GRAMMAR,
    AxisText,
    FeatureText,
    KeypointText,
    is_keypoint,
    parse_axis,
    parse_feature,
    parse_keypoint,
)
from common.lib.control.features.world_axis import WorldAxis

__all__ = [
    "FEATURES",
    "GRAMMAR",
    "KINDS",
    "MIN_ALONG_M",
    "Along",
    "AttachMode",
    "AxisFeature",
    "AxisText",
    "CrossProd",
    "EdgeTangent",
    "EefAxis",
    "EefTcp",
    "Feature",
    "FeatureBase",
    "FeatureKind",
    "FeatureRole",
    "FeatureState",
    "FeatureText",
    "KeypointFeature",
    "KeypointText",
    "Negated",
    "ObjectKeypoint",
    "Reference",
    "SurfaceNormal",
    "WorldAxis",
    "feature_kind",
    "is_keypoint",
    "parse_axis",
    "parse_feature",
    "parse_keypoint",
]
