"""``along(k1,k2)``: the unit direction from keypoint k1 to keypoint k2 (derived)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np

from common.contracts.errors import ValidationFailedError
from common.lib.control.features.base import AxisFeature, Function, KeypointArg, PromptRow
from common.lib.geometry import vector_norm

if TYPE_CHECKING:
    from common.lib.control.features.state import FeatureState

MIN_ALONG_M = 1e-3
"""At compile time the two keypoints must be at least this far apart (m)."""


class Along(AxisFeature):
    """Unit direction from keypoint ``start`` to keypoint ``end`` (base frame)."""

    kind: Literal["along"] = "along"
    start: KeypointArg
    end: KeypointArg

    role = "derived"
    syntax = Function()
    prompt = PromptRow("`along(k1,k2)`", "unit direction from keypoint k1 to keypoint k2")
    order = 70

    def __str__(self) -> str:
        return f"along({self.start},{self.end})"

    def current(self, state: FeatureState) -> np.ndarray:
        return state.direction(self, state.point(self.end) - state.point(self.start))

    def derive(self, *inputs: np.ndarray) -> np.ndarray:
        start, end = inputs
        vector = end - start
        if vector_norm(vector) < MIN_ALONG_M:
            raise ValidationFailedError(
                f"{self} is degenerate: its keypoints are {vector_norm(vector) * 1e3:.2f} "
                f"mm apart (need ≥ {MIN_ALONG_M * 1e3:.0f} mm)"
            )
        return vector / vector_norm(vector)
