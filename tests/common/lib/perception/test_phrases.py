"""The words of feedback phrases: directions in the base frame, amounts with units, more/less."""

from __future__ import annotations

import pytest

from common.lib.perception.phrases import (
    direction_vector,
    find_adjustment,
    find_amount,
    find_direction,
)

DIRECTIONS = {
    "further left": (0, 1, 0),
    "a bit to the right": (0, -1, 0),
    "move it forward": (1, 0, 0),
    "2 cm toward the robot": (-1, 0, 0),
    "toward robot": (-1, 0, 0),
    "release higher": (0, 0, 1),
    "too far left": (0, -1, 0),
    "too low": (0, 0, 1),
    "too high": (0, 0, -1),
}


def test_directions_are_the_robots_and_too_turns_them_round():
    found = {text: find_direction(text) for text in DIRECTIONS}
    assert {text: d.vector if d else None for text, d in found.items()} == {
        text: tuple(float(c) for c in v) for text, v in DIRECTIONS.items()
    }


def test_direction_filters():
    assert find_direction("higher and further left", axes=(0, 1)).vector == (0.0, 1.0, 0.0)
    assert find_direction("put it left", need_more=True) is None
    assert find_direction("a little further back", need_more=True).vector == (-1.0, 0.0, 0.0)
    assert direction_vector("away from the robot") == (1.0, 0.0, 0.0)


@pytest.mark.parametrize(
    ("text", "quantity", "si"),
    [
        ("2 cm further left", "length", 0.02),
        ("by 15 mm", "length", 0.015),
        ("higher by 0.05", "length", 0.05),
        ("more force by 2 n", "force", 2.0),
        ("3 N harder", "force", 3.0),
        ("5 cm/s slower", "length", None),
        ("by 5 cm", "force", None),
        ("higher", "length", None),
    ],
)
def test_amounts_take_their_units_from_the_unit_table(text, quantity, si):
    found = find_amount(text, quantity)
    assert found == (pytest.approx(si) if si is not None else None), text


def test_adjustments():
    assert (find_adjustment("press harder").kind, find_adjustment("press harder").sign) == (
        "force",
        1.0,
    )
    assert find_adjustment("it went too fast").sign == -1.0
    assert find_adjustment("more clearance").kind == "height"
    assert find_adjustment("lower") is None
