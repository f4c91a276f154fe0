"""``crossprod(a1,a2)``: the unit vector a1 × a2 (derived)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np

from common.contracts.errors import ValidationFailedError
from common.lib.control.features.base import AxisArg, AxisFeature, Function, PromptRow
from common.lib.geometry import cross, vector_norm

if TYPE_CHECKING:
    from common.lib.control.features.state import FeatureState

MIN_CROSS_NORM = 1e-6
"""At compile time ``|a1 × a2|`` must be at least this (the axes are not parallel)."""


class CrossProd(AxisFeature):
    """Unit vector ``first × second`` (base frame)."""

    kind: Literal["crossprod"] = "crossprod"
    first: AxisArg
    second: AxisArg

    role = "derived"
    syntax = Function()
    prompt = PromptRow("`crossprod(a1,a2)`", "unit vector a1 × a2")
    order = 80

    def __str__(self) -> str:
        return f"crossprod({self.first},{self.second})"

    def current(self, state: FeatureState) -> np.ndarray:
        return state.direction(self, cross(state.axis(self.first), state.axis(self.second)))

    def derive(self, *inputs: np.ndarray) -> np.ndarray:
        first, second = inputs
        vector = np.cross(first, second)
        if vector_norm(vector) < MIN_CROSS_NORM:
            raise ValidationFailedError(f"{self} is degenerate: its two axes are parallel")
        return vector / vector_norm(vector)
