"""``eef_x|eef_y|eef_z``: the end-effector axes (robot state)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np

from common.lib.control.features.base import AxisFeature, PromptRow, Spelled

if TYPE_CHECKING:
    from common.lib.control.features.state import FeatureState


class EefAxis(AxisFeature):
    """An end-effector axis: x orthogonal, y pinch (finger closing), z approach.

    Its value is a column of the measured TCP rotation (base frame).
    """

    kind: Literal["eef_axis"] = "eef_axis"
    axis: Literal["x", "y", "z"]

    role = "robot"
    syntax = Spelled(("eef_x", "eef_y", "eef_z"), lambda text: EefAxis(axis=text[-1]))
    hint = "eef_x|y|z"
    prompt = PromptRow(
        "`eef_x`, `eef_y`, `eef_z`",
        "gripper axes: x orthogonal to the fingers, y the pinch (finger-closing) direction, z "
        "the approach direction (out of the gripper, towards the fingertips)",
    )
    order = 30

    def __str__(self) -> str:
        return f"eef_{self.axis}"

    def current(self, state: FeatureState) -> np.ndarray:
        return state.tcp_rotation[:, "xyz".index(self.axis)].copy()
