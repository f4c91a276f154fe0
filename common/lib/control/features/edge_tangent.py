"""``edge_tangent(k)``: the unit tangent of the object edge nearest keypoint k (grounded)."""

from __future__ import annotations

from typing import Literal

from common.lib.control.features.base import AxisAtKeypoint, KeypointArg, PromptRow


class EdgeTangent(AxisAtKeypoint):
    """Unit tangent of the object edge nearest a keypoint (base frame)."""

    kind: Literal["edge_tangent"] = "edge_tangent"
    at: KeypointArg

    prompt = PromptRow("`edge_tangent(k)`", "unit tangent of the object edge nearest keypoint k")
    order = 60
