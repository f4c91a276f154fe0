"""Numbered segment marks drawn on the image sent to a pointing model ("set-of-marks").

Each labelled segment gets its number (the segment id) drawn at a point inside its mask, in
white on a black box, with a built-in 5×7 digit font (no imaging library needed). The prompt
lists ``number: label`` so that the model can tell similar objects apart.
"""

from __future__ import annotations

import numpy as np

from common.contracts.observation import Observation

_FONT = {
    "0": ("01110", "10001", "10011", "10101", "11001", "10001", "01110"),
    "1": ("00100", "01100", "00100", "00100", "00100", "00100", "01110"),
    "2": ("01110", "10001", "00001", "00010", "00100", "01000", "11111"),
    "3": ("11110", "00001", "00001", "01110", "00001", "00001", "11110"),
    "4": ("00010", "00110", "01010", "10010", "11111", "00010", "00010"),
    "5": ("11111", "10000", "11110", "00001", "00001", "10001", "01110"),
    "6": ("00110", "01000", "10000", "11110", "10001", "10001", "01110"),
    "7": ("11111", "00001", "00010", "00100", "01000", "01000", "01000"),
    "8": ("01110", "10001", "10001", "01110", "10001", "10001", "01110"),
    "9": ("01110", "10001", "10001", "01111", "00001", "00010", "01100"),
}
SCALE = 2
UNMARKED = frozenset({"table", "robot"})
"""Segments that get no mark (the support and the arm)."""


def _glyphs(text: str) -> np.ndarray:
    rows = [" ".join(_FONT[c][r] for c in text).replace(" ", "0") for r in range(7)]
    bitmap = np.array([[ch == "1" for ch in row] for row in rows], dtype=bool)
    return np.kron(bitmap, np.ones((SCALE, SCALE), dtype=bool))


def mark_anchor(mask: np.ndarray) -> tuple[int, int] | None:
    """(u, v) of the mask pixel nearest the mask's centroid, or None for an empty mask."""
    vv, uu = np.nonzero(mask)
    if len(vv) == 0:
        return None
    cu, cv = uu.mean(), vv.mean()
    k = int(np.argmin((uu - cu) ** 2 + (vv - cv) ** 2))
    return int(uu[k]), int(vv[k])


def draw_marks(observation: Observation) -> tuple[np.ndarray, dict[int, str]]:
    """A copy of the RGB image with each object's segment id drawn on it, and id → label."""
    image = observation.rgb.copy()
    height, width = image.shape[:2]
    shown: dict[int, str] = {}
    for segment_id, label in sorted(observation.labels.items()):
        if label in UNMARKED:
            continue
        anchor = mark_anchor(observation.segmentation == segment_id)
        if anchor is None:
            continue
        glyph = _glyphs(str(segment_id))
        gh, gw = glyph.shape
        u0 = int(np.clip(anchor[0] - gw // 2 - 1, 0, max(width - gw - 2, 0)))
        v0 = int(np.clip(anchor[1] - gh // 2 - 1, 0, max(height - gh - 2, 0)))
        box = image[v0 : v0 + gh + 2, u0 : u0 + gw + 2]
        box[...] = 0
        inner = box[1 : 1 + gh, 1 : 1 + gw]
        inner[glyph[: inner.shape[0], : inner.shape[1]]] = 255
        shown[segment_id] = label
    return image, shown
