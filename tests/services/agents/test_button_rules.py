"""The button approach rules on synthetic views: the pitch keeps the palm off the housing
face, and where no pitch clears what stands in front the leg in comes down steeper."""

from __future__ import annotations

import math

import numpy as np
import pytest

from services.agents.heuristic import rules_contact as rc


def _view(obstacles: np.ndarray) -> rc._ButtonView:
    return rc._ButtonView(np.array([0.5, -0.2, 0.1]), np.array([0.0, 1.0]), obstacles)


def _block(out: tuple[float, float], side: tuple[float, float], up: tuple[float, float]):
    grid = np.meshgrid(*(np.linspace(*span, 8) for span in (out, side, up)), indexing="ij")
    return np.column_stack([g.ravel() for g in grid])


@pytest.fixture
def seen(monkeypatch):
    def use(obstacles: np.ndarray) -> None:
        monkeypatch.setattr(rc, "_button_view", lambda facts: _view(obstacles))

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
