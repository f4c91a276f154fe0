"""The button approach rules on synthetic views: the pitch keeps the palm off the housing
face, and where no pitch clears what stands in front the leg in comes down steeper."""

from __future__ import annotations

import math

import numpy as np
import pytest

from services.agents.heuristic import rules_contact as rc


def _view(obstacles: np.ndarray, owner: str = "can") -> rc.ButtonView:
    front, normal = np.array([0.5, -0.2, 0.1]), np.array([0.0, 1.0])
    return rc.ButtonView(front, normal, obstacles, (owner,) * len(obstacles))


def _block(out: tuple[float, float], side: tuple[float, float], up: tuple[float, float]):
    grid = np.meshgrid(*(np.linspace(*span, 8) for span in (out, side, up)), indexing="ij")
    return np.column_stack([g.ravel() for g in grid])


@pytest.fixture
def seen(monkeypatch):
    def use(obstacles: np.ndarray) -> None:
        monkeypatch.setattr(rc, "button_view_of", lambda facts: _view(obstacles))

    return use


def _leg(point: list[float]) -> tuple[float, float]:
    """(out, rise) of the turn point relative to the standoff."""
    return point[2] - rc.BUTTON_STANDOFF_M, abs(point[1])


def test_the_steepest_pitch_keeps_the_palm_edge_off_a_pushed_in_buttons_face():
    high = rc.BUTTON_PITCH_RANGE_RAD[1]
    palm_edge_in_front = 0.05 * math.cos(high) - 0.03 * math.sin(high)
    assert palm_edge_in_front >= 0.004  # 4 mm: a 4° error in the normal still clears it


def test_a_clear_front_turns_on_the_pitched_line(seen):
    seen(np.zeros((0, 3)))
    pitch, _ = rc._pitch(None)
    out, rise = _leg(rc._clear_point(None))
    assert pitch == pytest.approx(rc.BUTTON_PITCH_RANGE_RAD[0])
    assert math.atan2(rise, out) == pytest.approx(pitch, abs=1e-3)


def test_a_can_in_front_brings_the_leg_in_down_over_it(seen):
    seen(_block((0.11, 0.18), (-0.11, -0.036), (-0.09, 0.04)))  # a can beside the line in
    pitch, _ = rc._pitch(None)
    out, rise = _leg(rc._clear_point(None))
    assert math.atan2(rise, out) >= pitch + rc.STEEP_LEG_RAD - 1e-3
    # the palm's lower edge (3 cm below the axis, 3.5 cm behind the TCP) along the leg in
    behind = np.array([math.cos(pitch), math.sin(pitch)]) * 0.035
    below = np.array([math.sin(pitch), -math.cos(pitch)]) * 0.03
    for t in np.linspace(0.0, 1.0, 50):
        tcp = np.array([rc.BUTTON_STANDOFF_M + t * out, t * rise])
        edge = tcp + behind + below
        if 0.11 <= edge[0] <= 0.18:
            assert edge[1] >= 0.04 + 0.02


def test_a_can_standing_on_the_line_in_is_struck_and_one_beside_the_band_is_not():
    """A can 6 cm wide, 8 cm in front of the button and 3 cm taller than it: no pitch takes
    the palm over it, so it must be moved first; the same can beside the hand's band is
    left where it is."""
    on_line = _block((0.08, 0.14), (-0.03, 0.03), (-0.1, 0.03))
    clearance, struck = rc.struck_in_front(_view(on_line))
    assert clearance < rc.PALM_OFF_LINE_M and struck == ("can",)
    beside = on_line + np.array([0.0, rc.HAND_HALF_WIDTH_M + 0.04, 0.0])
    assert rc.struck_in_front(_view(beside)) == (math.inf, ())
