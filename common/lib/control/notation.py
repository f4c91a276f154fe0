"""Number formats of the program listing (:mod:`services.compiler.render`).

Positions and offsets in metres with 3 decimals, angles in degrees with 1 decimal. Controller
and feature kinds format their own lines with these, so every line reads alike.
"""

from __future__ import annotations

import math
from collections.abc import Iterable


def triple(values: Iterable[float]) -> str:
    """``(0.512, -0.103, 0.031)``: a point, offset or direction, 3 decimals."""
    return "(" + ", ".join(f"{float(v):.3f}" for v in values) + ")"


def degrees(radians: float) -> str:
    """``32.0°``: an angle given in radians, shown in degrees with 1 decimal."""
    return f"{math.degrees(radians):.1f}°"
