"""PosDMPLetter(k, a, l, h): a learned stroke of letter l, h tall, at keypoint k, plane ⟂ a.

The letter's pen path (unit height) is scaled by ``h`` (m) with its lower-left corner on
``k``; the letter's "up" is ``x_t`` and its "right" is ``−y_t`` (:data:`LETTER_TO_PLANE`), so
on a table (``a = world_z``) it reads upright from the robot's side, and on a board facing the
robot (``a = −world_x``) "up" is world up. How it is reproduced and tracked:
:mod:`.planar_dmp`.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from common.lib.control.controllers.base import (
    FeatureShow,
    FieldQuantity,
    LetterParam,
    ScalarParam,
    axis_field,
    field_quantities,
    keypoint_field,
)
from common.lib.control.controllers.planar_dmp import PlanarDMP, PlanarDMPController
from common.lib.control.dmp import similarity
from common.lib.control.features import AxisText, EefTcp, KeypointFeature, KeypointText

LETTER_TO_PLANE = np.array([[0.0, 1.0], [-1.0, 0.0]])
"""Letter coordinates (u right, v up) → task-plane coordinates (x_t, y_t): x_t = v, y_t = −u."""


class PosDMPLetterController(PlanarDMPController):
    """Grounded :class:`PosDMPLetter`."""

    spec: PosDMPLetter

    def placement(self, spec: PosDMPLetter) -> tuple[KeypointFeature, str, np.ndarray]:
        """Lower-left corner on ``origin``, upright, scaled by ``height``."""
        return (
            spec.origin,
            f"letter_{spec.letter.upper()}",
            similarity(LETTER_TO_PLANE, float(spec.height)),
        )


class PosDMPLetter(PlanarDMP):
    """A learned stroke of ``letter`` (``height`` m tall) at ``origin`` in the plane ⟂ ``axis``."""

    type: Literal["PosDMPLetter"] = "PosDMPLetter"
    origin: KeypointText = keypoint_field("the keypoint at the letter's lower-left corner")
    axis: AxisText = axis_field("the normal of the writing plane")
    letter: LetterParam = Field(description="one letter A-Z (either case)")
    height: ScalarParam = Field(0.05, description="the letter's height, m (> 0)")
    control: KeypointText = keypoint_field("the point that writes", EefTcp())

    prompt = (
        "a learned stroke of the single letter `letter`, `height` (m, default 0.05) tall, "
        "at keypoint `origin` in the plane perpendicular to `axis`"
    )
    size_field = "height"
    order = 80
    quantities = field_quantities(
        letter=FieldQuantity(None, frozenset({"letter"})),
        height=FieldQuantity("length", frozenset({"scalar"})),
    )
    runtime = PosDMPLetterController

    def listing(self, show: FeatureShow) -> str:
        """``PosDMPLetter(eef_tcp writes 'S' 0.040 m tall from …, plane ⟂ …)``."""
        return (
            f"PosDMPLetter({self.control} writes {self.letter.upper()!r} "
            f"{float(self.height):.3f} m tall from {show(self.origin)}, "  # type: ignore[arg-type]
            f"plane ⟂ {show(self.axis)})"
        )
