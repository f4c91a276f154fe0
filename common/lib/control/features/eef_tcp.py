"""``eef_tcp``: the end effector's tool centre point (robot state)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np

from common.lib.control.features.base import KeypointFeature, PromptRow, Spelled

if TYPE_CHECKING:
    from common.lib.control.features.state import FeatureState


class EefTcp(KeypointFeature):
    """The end effector's tool centre point (between the fingertips), m, base frame."""

    kind: Literal["eef_tcp"] = "eef_tcp"

    role = "robot"
    syntax = Spelled(("eef_tcp",), lambda _: EefTcp())
    prompt = PromptRow("`eef_tcp`", "the gripper's tool centre point, between the fingertips")
    order = 10

    def __str__(self) -> str:
        return "eef_tcp"

    def current(self, state: FeatureState) -> np.ndarray:
        return state.tcp_position.copy()
