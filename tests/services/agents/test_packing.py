"""Container layouts: strips in a box, a row slid inside a round bowl (pure geometry)."""

from __future__ import annotations

import numpy as np
import pytest

from services.agents.heuristic.packing import Item, centre_row, strip_layout

CAN = Item(0.033, 0.033, bar=False)
TOY = Item(0.025, 0.025, bar=False)
MARKER = Item(0.011, 0.071, bar=True)
REMOTE = Item(0.022, 0.09, bar=True)


def _extent(centre: np.ndarray, item: Item, long_axis: int) -> tuple[np.ndarray, np.ndarray]:
    """Half sizes of an item's footprint as laid out (bars along the long axis)."""
    half = np.full(2, item.half_length)
    if item.bar:
        half[1 - long_axis] = item.half_width
    return centre - half, centre + half


def test_strips_keep_every_object_inside_and_apart() -> None:
    inside = np.array([0.08, 0.10])
    items = [TOY, CAN, MARKER, REMOTE]
    centres = strip_layout(inside, items, gap_m=0.008)
    assert centres is not None
    boxes = [_extent(c, item, long_axis=1) for c, item in zip(centres, items, strict=True)]
    for low, high in boxes:
        assert np.all(low >= -inside - 1e-9) and np.all(high <= inside + 1e-9)
    for i, (low_a, high_a) in enumerate(boxes):
        for low_b, high_b in boxes[i + 1 :]:
            overlap = np.minimum(high_a, high_b) - np.maximum(low_a, low_b)
            assert np.any(overlap <= -0.008 + 1e-9), "two objects closer than the gap"


def test_strips_refuse_what_does_not_fit() -> None:
    assert strip_layout(np.array([0.07, 0.09]), [TOY, CAN, MARKER, REMOTE], 0.01) is None
    long_bar = Item(0.01, 0.12, bar=True)
    assert strip_layout(np.array([0.08, 0.10]), [long_bar], 0.01) is None


def test_a_bar_in_a_round_bowl_slides_toward_the_centre() -> None:
    lemon, banana = Item(0.023, 0.035, bar=False), Item(0.014, 0.07, bar=True)
    positions = np.array([0.032, -0.032])  # a row centred on the bowl
    slide = centre_row(positions, [lemon, banana], radius_m=0.08)
    assert slide > 0.0, "the banana (at −3.2 cm) must come nearer the centre"
    banana_at = positions[1] + slide
    assert np.sqrt(0.08**2 - banana_at**2) > banana.half_length
    assert 0.08 - abs(positions[0] + slide) > lemon.half_length


@pytest.mark.parametrize("positions", [np.array([-0.03, 0.03]), np.array([0.0])])
def test_a_row_that_fits_symmetrically_stays(positions: np.ndarray) -> None:
    items = [Item(0.02, 0.02, bar=False)] * len(positions)
    assert centre_row(positions, items, radius_m=0.08) == pytest.approx(0.0)
