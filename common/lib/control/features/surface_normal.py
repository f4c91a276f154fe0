"""``surface_normal(k)``: the unit normal of the surface at keypoint k (grounded)."""

from __future__ import annotations

from typing import Literal

from common.lib.control.features.base import AxisAtKeypoint, KeypointArg, PromptRow


class SurfaceNormal(AxisAtKeypoint):
    """Unit normal of the surface at a keypoint, pointing out of the surface (base frame)."""

    kind: Literal["surface_normal"] = "surface_normal"
    at: KeypointArg

    prompt = PromptRow(
        "`surface_normal(k)`",
        "unit normal of the surface at keypoint k, pointing out of the surface",
    )
    order = 50
