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
    ControllerBase,
    LetterParam,
    ScalarParam,
    axis_field,
    keypoint_field,
)
from common.lib.control.controllers.kind import ControllerKind, FeatureShow, FieldQuantity
from common.lib.control.controllers.planar_dmp import PlanarDMPController, plan_dmp
from common.lib.control.dmp import similarity
from common.lib.control.features import AxisText, EefTcp, KeypointFeature, KeypointText

LETTER_TO_PLANE = np.array([[0.0, 1.0], [-1.0, 0.0]])
"""Letter coordinates (u right, v up) → task-plane coordinates (x_t, y_t): x_t = v, y_t = −u."""


class PosDMPLetter(ControllerBase):
    """A learned stroke of ``letter`` (``height`` m tall) at ``origin`` in the plane ⟂ ``axis``."""

    type: Literal["PosDMPLetter"] = "PosDMPLetter"
    origin: KeypointText = keypoint_field("the keypoint at the letter's lower-left corner")
    axis: AxisText = axis_field("the normal of the writing plane")
    letter: LetterParam = Field(description="one letter A-Z (either case)")
    height: ScalarParam = Field(0.05, description="the letter's height, m (> 0)")
    control: KeypointText = keypoint_field("the point that writes", EefTcp())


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


def render(c: PosDMPLetter, show: FeatureShow) -> str:
    """``PosDMPLetter(eef_tcp writes 'S' 0.040 m tall from …, plane ⟂ …)``."""
    return (
        f"PosDMPLetter({c.control} writes {c.letter.upper()!r} "
        f"{float(c.height):.3f} m tall from {show(c.origin)}, "  # type: ignore[arg-type]
        f"plane ⟂ {show(c.axis)})"
    )


def check(c: PosDMPLetter) -> str | None:
    """A letter needs a positive height."""
    return f"height must be > 0 m, got {c.height}" if float(c.height) <= 0.0 else None  # type: ignore[arg-type]


KIND = ControllerKind(
    schema=PosDMPLetter,
    build=PosDMPLetterController,
    render=render,
    plan=plan_dmp,
    check=check,
    quantities={
        "letter": FieldQuantity(None, frozenset({"letter"})),
        "height": FieldQuantity("length", frozenset({"scalar"})),
    },
    prompt="a learned stroke of the single letter `letter`, `height` (m, default 0.05) tall, "
    "at keypoint `origin` in the plane perpendicular to `axis`",
    order=80,
)
