"""Where several objects go inside one container (container-local geometry, m).

Two layouts, both from measured sizes only:

* :func:`strip_layout` — a box-shaped container: every bar lies along the container's long
  side in a strip of its own, the compact objects stand in columns along the long side
  beside them. A bar too long for the inside, or strips wider than the inside, give None.
* :func:`centre_row` — a round container: the objects of one row (across the bars) are slid
  along the row so that the worst of them has the most room inside the circle, a bar needing
  a chord at least as long as itself.

Positions are in the container's footprint frame: coordinates along ``footprint.axes`` from
its centre.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SLIDE_STEP_M = 0.002
"""Resolution of the slide along a round container's row (m)."""


@dataclass(frozen=True)
class Item:
    """One object to put in: half its width across its length and half its length (m)."""

    half_width: float
    half_length: float
    bar: bool


def strip_layout(inside_half: np.ndarray, items: list[Item], gap_m: float) -> np.ndarray | None:
    """(N, 2) centres of ``items`` inside a rectangle of half sides ``inside_half`` (the
    footprint frame), or None when they do not fit.

    Across the long side the inside is divided into strips, at least ``gap_m`` apart: one per
    bar (its length along the long side), then columns of the compact objects, biggest
    first, each column as many as fit along the long side. Room left over widens every gap
    alike, so nothing comes down against a wall.
    """
    long_axis = int(np.argmax(inside_half))
    short_axis = 1 - long_axis
    length = 2 * float(inside_half[long_axis])
    strips: list[list[int]] = []
    widths: list[float] = []
    for index, item in enumerate(items):
        if item.bar:
            if 2 * item.half_length > length:
                return None
            strips.append([index])
            widths.append(2 * item.half_width)
    compact = sorted(
        (i for i, item in enumerate(items) if not item.bar), key=lambda i: -items[i].half_length
    )
    column: list[int] = []
    for index in compact:
        size = 2 * items[index].half_length
        used = sum(2 * items[i].half_length + gap_m for i in column)
        if column and used + size > length:
            strips.append(column)
            widths.append(max(2 * items[i].half_length for i in column))
            column = []
        if size > length:
            return None
        column.append(index)
    if column:
        strips.append(column)
        widths.append(max(2 * items[i].half_length for i in column))
    room = 2 * float(inside_half[short_axis]) - sum(widths) - gap_m * (len(strips) - 1)
    if room < 0:
        return None
    extra = room / (len(strips) + 1)
    centres = np.zeros((len(items), 2))
    across = -float(inside_half[short_axis]) + extra
    for strip, width in zip(strips, widths, strict=True):
        sizes = [2 * items[i].half_length for i in strip]
        spacing = (length - sum(sizes)) / (len(strip) + 1)
        along = -length / 2
        for index, size in zip(strip, sizes, strict=True):
            along += spacing
            centres[index, short_axis] = across + width / 2
            centres[index, long_axis] = along + size / 2
            along += size
        across += width + gap_m + extra
    return centres


def centre_row(positions: np.ndarray, items: list[Item], radius_m: float) -> float:
    """How far (m) to slide a row of ``items`` at ``positions`` (m along the row, from the
    round container's centre) so that the least room any of them has inside ``radius_m`` is
    greatest: a compact object needs its half length clear of the circle, a bar (lying
    across the row) a chord longer than itself, and its half width clear too."""

    def least_room(slide: float) -> float:
        rooms = []
        for position, item in zip(positions + slide, items, strict=True):
            side = radius_m - abs(position)
            if item.bar:
                chord = np.sqrt(max(radius_m**2 - position**2, 0.0))
                rooms.append(min(chord - item.half_length, side - item.half_width))
            else:
                rooms.append(side - item.half_length)
        return min(rooms)

    slides = np.arange(-radius_m, radius_m + SLIDE_STEP_M / 2, SLIDE_STEP_M)
    best = max(slides, key=lambda s: (round(least_room(float(s)), 4), -abs(float(s))))
    return float(best) if least_room(float(best)) > least_room(0.0) else 0.0
