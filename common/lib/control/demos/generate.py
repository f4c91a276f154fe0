"""Generate the shipped DMP demonstrations from stroke definitions (run once; output committed).

    .venv/bin/python -m common.lib.control.demos.generate

Writes ``spiral.json`` and ``letters.json`` beside this file. Every demonstration is a 2-D
path sampled uniformly in (unit) time, starting and ending at rest:

* spiral: Archimedean, centre (0, 0) to radius 1 in three counter-clockwise turns, ending at
  (1, 0); the angle follows a minimum-jerk profile.
* letters A–Z: one continuous pen-down path per letter (strokes retrace where a pen would
  lift), in a box of height 1 and width 0.6 with the origin at the lower-left corner, u to the
  right and v up. The path stops at every segment end (minimum-jerk per segment, time per
  segment proportional to its length), as a hand would at a corner.
"""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path

import numpy as np

from common.lib.control.profile import min_jerk

logger = logging.getLogger(__name__)

DEMO_DIR = Path(__file__).resolve().parent
SPIRAL_SAMPLES = 400
LETTER_SAMPLES = 400
SPIRAL_TURNS = 3
DECIMALS = 6

# A segment is ("L", x, y): a line to (x, y); or ("E", cx, cy, rx, ry, a0_deg, a1_deg): an
# elliptical arc from angle a0 to a1 (counter-clockwise when a1 > a0). Each path starts at
# its first point; an arc's start must be where the previous segment ended.
Segment = tuple
_LETTERS: dict[str, tuple[tuple[float, float], list[Segment]]] = {
    "A": ((0, 0), [("L", 0.3, 1), ("L", 0.6, 0), ("L", 0.45, 0.5), ("L", 0.15, 0.5)]),
    "B": (
        (0, 0),
        [
            ("L", 0, 1),
            ("L", 0.35, 1),
            ("E", 0.35, 0.75, 0.25, 0.25, 90, -90),
            ("L", 0, 0.5),
            ("L", 0.35, 0.5),
            ("E", 0.35, 0.25, 0.25, 0.25, 90, -90),
            ("L", 0, 0),
        ],
    ),
    "C": (
        (0.3 + 0.3 * math.cos(math.radians(45)), 0.5 + 0.5 * math.sin(math.radians(45))),
        [("E", 0.3, 0.5, 0.3, 0.5, 45, 315)],
    ),
    "D": ((0, 0), [("L", 0, 1), ("L", 0.2, 1), ("E", 0.2, 0.5, 0.4, 0.5, 90, -90), ("L", 0, 0)]),
    "E": (
        (0.6, 1),
        [("L", 0, 1), ("L", 0, 0.5), ("L", 0.45, 0.5), ("L", 0, 0.5), ("L", 0, 0), ("L", 0.6, 0)],
    ),
    "F": ((0.6, 1), [("L", 0, 1), ("L", 0, 0.5), ("L", 0.45, 0.5), ("L", 0, 0.5), ("L", 0, 0)]),
    "G": (
        (0.3 + 0.3 * math.cos(math.radians(45)), 0.5 + 0.5 * math.sin(math.radians(45))),
        [("E", 0.3, 0.5, 0.3, 0.5, 45, 360), ("L", 0.35, 0.5)],
    ),
    "H": ((0, 1), [("L", 0, 0), ("L", 0, 0.5), ("L", 0.6, 0.5), ("L", 0.6, 1), ("L", 0.6, 0)]),
    "I": ((0.1, 1), [("L", 0.5, 1), ("L", 0.3, 1), ("L", 0.3, 0), ("L", 0.1, 0), ("L", 0.5, 0)]),
    "J": ((0.6, 1), [("L", 0.6, 0.3), ("E", 0.3, 0.3, 0.3, 0.3, 0, -180)]),
    "K": ((0, 1), [("L", 0, 0), ("L", 0, 0.4), ("L", 0.6, 1), ("L", 0.2, 0.6), ("L", 0.6, 0)]),
    "L": ((0, 1), [("L", 0, 0), ("L", 0.6, 0)]),
    "M": ((0, 0), [("L", 0, 1), ("L", 0.3, 0.4), ("L", 0.6, 1), ("L", 0.6, 0)]),
    "N": ((0, 0), [("L", 0, 1), ("L", 0.6, 0), ("L", 0.6, 1)]),
    "O": ((0.3, 1), [("E", 0.3, 0.5, 0.3, 0.5, 90, 450)]),
    "P": (
        (0, 0),
        [("L", 0, 1), ("L", 0.35, 1), ("E", 0.35, 0.75, 0.25, 0.25, 90, -90), ("L", 0, 0.5)],
    ),
    "Q": (
        (0.3 + 0.3 * math.cos(math.radians(-45)), 0.5 + 0.5 * math.sin(math.radians(-45))),
        [("E", 0.3, 0.5, 0.3, 0.5, -45, 315), ("L", 0.65, 0)],
    ),
    "R": (
        (0, 0),
        [
            ("L", 0, 1),
            ("L", 0.35, 1),
            ("E", 0.35, 0.75, 0.25, 0.25, 90, -90),
            ("L", 0, 0.5),
            ("L", 0.25, 0.5),
            ("L", 0.6, 0),
        ],
    ),
    "S": (
        (0.3 + 0.3 * math.cos(math.radians(30)), 0.75 + 0.25 * math.sin(math.radians(30))),
        [("E", 0.3, 0.75, 0.3, 0.25, 30, 270), ("E", 0.3, 0.25, 0.3, 0.25, 90, -150)],
    ),
    "T": ((0, 1), [("L", 0.6, 1), ("L", 0.3, 1), ("L", 0.3, 0)]),
    "U": ((0, 1), [("L", 0, 0.3), ("E", 0.3, 0.3, 0.3, 0.3, 180, 360), ("L", 0.6, 1)]),
    "V": ((0, 1), [("L", 0.3, 0), ("L", 0.6, 1)]),
    "W": ((0, 1), [("L", 0.15, 0), ("L", 0.3, 0.6), ("L", 0.45, 0), ("L", 0.6, 1)]),
    "X": ((0, 1), [("L", 0.6, 0), ("L", 0.3, 0.5), ("L", 0.6, 1), ("L", 0, 0)]),
    "Y": ((0, 1), [("L", 0.3, 0.5), ("L", 0.6, 1), ("L", 0.3, 0.5), ("L", 0.3, 0)]),
    "Z": ((0, 1), [("L", 0.6, 1), ("L", 0, 0), ("L", 0.6, 0)]),
}


def _segment_points(start: np.ndarray, segment: Segment, fractions: np.ndarray) -> np.ndarray:
    """Points at arc-length fractions (0..1) along one segment."""
    if segment[0] == "L":
        end = np.array(segment[1:3], dtype=float)
        return start + fractions[:, None] * (end - start)
    _, cx, cy, rx, ry, a0, a1 = segment
    angles = np.radians(a0 + fractions * (a1 - a0))
    return np.column_stack((cx + rx * np.cos(angles), cy + ry * np.sin(angles)))


def _segment_length(start: np.ndarray, segment: Segment) -> float:
    dense = _segment_points(start, segment, np.linspace(0.0, 1.0, 257))
    return float(np.linalg.norm(np.diff(dense, axis=0), axis=1).sum())


def _segment_end(start: np.ndarray, segment: Segment) -> np.ndarray:
    return _segment_points(start, segment, np.array([1.0]))[0]


def stroke_path(start: tuple[float, float], segments: list[Segment], samples: int) -> np.ndarray:
    """Sample a stroke path uniformly in time (min-jerk per segment) → (samples × 2)."""
    origins = [np.array(start, dtype=float)]
    for segment in segments[:-1]:
        origins.append(_segment_end(origins[-1], segment))
    for origin, segment in zip(origins, segments, strict=True):
        if segment[0] == "E":
            gap = float(np.linalg.norm(_segment_points(origin, segment, np.zeros(1))[0] - origin))
            if gap > 1e-6:
                raise ValueError(f"arc {segment} does not start at {origin.tolist()}")
    lengths = np.array([_segment_length(o, s) for o, s in zip(origins, segments, strict=True)])
    bounds = np.concatenate(([0.0], np.cumsum(lengths) / lengths.sum()))
    out = np.empty((samples, 2))
    for i, t in enumerate(np.linspace(0.0, 1.0, samples)):
        k = min(int(np.searchsorted(bounds, t, side="right") - 1), len(segments) - 1)
        u = (t - bounds[k]) / (bounds[k + 1] - bounds[k])
        fraction = np.array([min_jerk(u)[0]])
        out[i] = _segment_points(origins[k], segments[k], fraction)[0]
    return out


def spiral_path(samples: int = SPIRAL_SAMPLES, turns: int = SPIRAL_TURNS) -> np.ndarray:
    """The unit Archimedean spiral demonstration (samples × 2)."""
    s = np.array([min_jerk(u)[0] for u in np.linspace(0.0, 1.0, samples)])
    angle = s * 2.0 * math.pi * turns
    return np.column_stack((s * np.cos(angle), s * np.sin(angle)))


def _rounded(points: np.ndarray) -> list[list[float]]:
    return [[round(float(x), DECIMALS) + 0.0 for x in row] for row in points]


def build() -> dict[str, dict]:
    """The content of every demo file, by file name."""
    letters = {
        letter: _rounded(stroke_path(start, segments, LETTER_SAMPLES))
        for letter, (start, segments) in sorted(_LETTERS.items())
    }
    return {
        "spiral.json": {
            "description": f"unit Archimedean spiral, {SPIRAL_TURNS} counter-clockwise turns "
            "from the centre to radius 1, ending at (1, 0); uniform in time",
            "points": _rounded(spiral_path()),
        },
        "letters.json": {
            "description": "letters A-Z, one pen-down path each, height 1, width 0.6, origin "
            "lower-left, u right, v up; uniform in time",
            "letters": letters,
        },
    }


def render(content: dict) -> str:
    """Canonical JSON text of one demo file."""
    return json.dumps(content, separators=(",", ":"), sort_keys=True) + "\n"


def main() -> None:
    """Write the demo files beside this module."""
    logging.basicConfig(level=logging.INFO)
    for name, content in build().items():
        path = DEMO_DIR / name
        path.write_text(render(content))
        logger.info("wrote %s (%d bytes)", path, path.stat().st_size)


if __name__ == "__main__":
    main()
