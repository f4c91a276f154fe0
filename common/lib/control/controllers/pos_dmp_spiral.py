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
    FeatureShow,
    FieldQuantity,
    ScalarParam,
    axis_field,
    field_quantities,
    keypoint_field,
)
from common.lib.control.controllers.planar_dmp import PlanarDMP, PlanarDMPController
from common.lib.control.dmp import similarity
from common.lib.control.features import AxisText, EefTcp, KeypointFeature, KeypointText


class PosDMPSpiralController(PlanarDMPController):
    """Grounded :class:`PosDMPSpiral`."""

    spec: PosDMPSpiral

    def placement(self, spec: PosDMPSpiral) -> tuple[KeypointFeature, str, np.ndarray]:
        """Centred on ``center``, scaled by ``radius``."""
        return spec.center, "spiral", similarity(np.eye(2), float(spec.radius))


class PosDMPSpiral(PlanarDMP):
    """A learned spiral of radius ``radius`` (m) around ``center`` in the plane ⟂ ``axis``.

    ``control`` is the point that traces it (the TCP unless a held tool's tip is named).
    """

    type: Literal["PosDMPSpiral"] = "PosDMPSpiral"
    center: KeypointText = keypoint_field("the keypoint the spiral turns around")
    axis: AxisText = axis_field("the normal of the spiral's plane")
    radius: ScalarParam = Field(description="the spiral's outer radius, m (> 0)")
    control: KeypointText = keypoint_field("the point that traces it", EefTcp())

    prompt = (
        "a learned spiral of radius `radius` (m) around keypoint `center`, in the plane "
        "perpendicular to `axis`, traced by `control` (default `eef_tcp`; name a held tool's tip "
        "to trace with it)"
    )
    size_field = "radius"
    order = 70
    quantities = field_quantities(radius=FieldQuantity("length", frozenset({"scalar"})))
    runtime = PosDMPSpiralController

    def listing(self, show: FeatureShow) -> str:
        """``PosDMPSpiral(eef_tcp around … , plane ⟂ …, radius 0.040 m)``."""
        return (
            f"PosDMPSpiral({self.control} around {show(self.center)}, plane ⟂ {show(self.axis)}, "
            f"radius {float(self.radius):.3f} m)"  # type: ignore[arg-type]
        )
