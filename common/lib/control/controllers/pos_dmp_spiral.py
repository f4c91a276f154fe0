"""PosDMPSpiral(k, a, r): a learned spiral of radius r around keypoint k, in the plane ⟂ a.

The unit spiral demonstration (three counter-clockwise turns about ``a`` from the centre out
to radius 1) is scaled by ``r`` (m) and centred on ``k``; its demo frame maps onto the task
plane ``(x_t, y_t)`` of ``a``. How it is reproduced and tracked:
:mod:`.planar_dmp`.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from common.lib.control.controllers.base import (
    ControllerBase,
    ScalarParam,
    axis_field,
    keypoint_field,
)
from common.lib.control.controllers.kind import ControllerKind, FeatureShow, FieldQuantity
from common.lib.control.controllers.planar_dmp import PlanarDMPController, plan_dmp
from common.lib.control.dmp import similarity
from common.lib.control.features import AxisText, EefTcp, KeypointFeature, KeypointText


class PosDMPSpiral(ControllerBase):
    """A learned spiral of radius ``radius`` (m) around ``center`` in the plane ⟂ ``axis``.

    ``control`` is the point that traces it (the TCP unless a held tool's tip is named).
    """

    type: Literal["PosDMPSpiral"] = "PosDMPSpiral"
    center: KeypointText = keypoint_field("the keypoint the spiral turns around")
    axis: AxisText = axis_field("the normal of the spiral's plane")
    radius: ScalarParam = Field(description="the spiral's outer radius, m (> 0)")
    control: KeypointText = keypoint_field("the point that traces it", EefTcp())


class PosDMPSpiralController(PlanarDMPController):
    """Grounded :class:`PosDMPSpiral`."""

    spec: PosDMPSpiral

    def placement(self, spec: PosDMPSpiral) -> tuple[KeypointFeature, str, np.ndarray]:
        """Centred on ``center``, scaled by ``radius``."""
        return spec.center, "spiral", similarity(np.eye(2), float(spec.radius))


def render(c: PosDMPSpiral, show: FeatureShow) -> str:
    """``PosDMPSpiral(eef_tcp around … , plane ⟂ …, radius 0.040 m)``."""
    return (
        f"PosDMPSpiral({c.control} around {show(c.center)}, plane ⟂ {show(c.axis)}, "
        f"radius {float(c.radius):.3f} m)"  # type: ignore[arg-type]
    )


def check(c: PosDMPSpiral) -> str | None:
    """A spiral needs a positive radius."""
    return f"radius must be > 0 m, got {c.radius}" if float(c.radius) <= 0.0 else None  # type: ignore[arg-type]


KIND = ControllerKind(
    schema=PosDMPSpiral,
    build=PosDMPSpiralController,
    render=render,
    plan=plan_dmp,
    check=check,
    quantities={"radius": FieldQuantity("length", frozenset({"scalar"}))},
    prompt="a learned spiral of radius `radius` (m) around keypoint `center`, in the plane "
    "perpendicular to `axis`, traced by `control` (default `eef_tcp`; name a held tool's tip "
    "to trace with it)",
    order=70,
)
