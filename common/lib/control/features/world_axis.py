"""``world_x|world_y|world_z``: the fixed robot-base axes."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np

from common.lib.control.features.base import AxisFeature, PromptRow, Spelled

if TYPE_CHECKING:
    from common.lib.control.features.state import FeatureState


class WorldAxis(AxisFeature):
    """A fixed robot-base axis: x front (away from the robot), y left, z up."""

    kind: Literal["world_axis"] = "world_axis"
    axis: Literal["x", "y", "z"]

    role = "fixed"
    syntax = Spelled(("world_x", "world_y", "world_z"), lambda text: WorldAxis(axis=text[-1]))
    hint = "world_x|y|z"
    prompt = PromptRow(
        "`world_x`, `world_y`, `world_z`", "fixed axes of the base frame: front, left, up"
    )
    order = 40

    def __str__(self) -> str:
        return f"world_{self.axis}"

    def constant(self) -> np.ndarray:
        return np.eye(3)["xyz".index(self.axis)]

    def current(self, state: FeatureState) -> np.ndarray:
        return self.constant()
