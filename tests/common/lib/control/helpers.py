"""Builders for feature tables, robot poses and tick contexts used by the control tests."""

from __future__ import annotations

import numpy as np

from common.contracts.program import ProgramFeature
from common.lib.control.features import FeatureState
from common.lib.control.objective import TickContext
from common.lib.geometry import arrays_to_pose
from common.runtime.settings import ExecutorSettings

SETTINGS = ExecutorSettings()
DOWN = np.diag([1.0, -1.0, -1.0])
"""TCP rotation with the approach axis (eef_z) pointing down."""


def table(**entries: tuple) -> dict[str, ProgramFeature]:
    """``name=(value, object)`` → feature table; names may use ``__`` for ``(``/``)``."""
    out = {}
    for text, (value, owner) in entries.items():
        out[text] = ProgramFeature(definition=text, value=value, object=owner)
    return out


def features_at(
    entries: dict[str, ProgramFeature],
    tcp=(0.4, 0.0, 0.3),
    rotation: np.ndarray = DOWN,
) -> FeatureState:
    """A FeatureState whose TCP is at ``tcp`` with ``rotation``."""
    state = FeatureState(entries)
    state.update(arrays_to_pose(np.asarray(tcp, dtype=float), rotation))
    return state


def context(features: FeatureState, elapsed_s: float = 0.0, **kwargs) -> TickContext:
    """A tick context with the default settings, a 2 s step and 0.25 m/s / 2 rad/s limits."""
    values = {
        "features": features,
        "settings": SETTINGS,
        "elapsed_s": elapsed_s,
        "duration_s": 2.0,
        "dt_s": 0.02,
        "max_speed_mps": 0.25,
        "max_angular_speed_radps": 2.0,
    }
    values.update(kwargs)
    return TickContext(**values)
