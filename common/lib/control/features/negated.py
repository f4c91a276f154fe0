"""``-a``: the opposite direction of axis a (derived)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np

from common.lib.control.features.base import AxisArg, AxisFeature, Prefix, PromptRow

if TYPE_CHECKING:
    from common.lib.control.features.state import FeatureState


class Negated(AxisFeature):
    """The opposite direction of another axis (base frame)."""

    kind: Literal["negated"] = "negated"
    axis: AxisArg

    role = "derived"
    syntax = Prefix("-")
    hint = "-<axis>"
    prompt = PromptRow(
        "`-a`",
        "the opposite direction of axis a, e.g. `-world_z` (down), `-surface_normal(k)` (into "
        "the surface)",
    )
    order = 90

    def __str__(self) -> str:
        return f"-{self.axis}"

    def current(self, state: FeatureState) -> np.ndarray:
        return -state.axis(self.axis)

    def derive(self, *inputs: np.ndarray) -> np.ndarray:
        (axis,) = inputs
        return -axis
