"""The opening's rectangle of a container seen with only some of its walls."""

from __future__ import annotations

import numpy as np

from common.lib.perception.shapes import min_area_rect
from services.grounding.containers import _wall_rect


def _wall(a: np.ndarray, b: np.ndarray, n: int = 40) -> np.ndarray:
    return a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)


def _turned(xy: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return xy @ np.array([[c, s], [-s, c]]) + np.array([0.55, -0.25])


def test_two_walls_of_an_l_give_the_walls_rectangle():
    # a dustpan's back wall (17.6 cm) and one side wall (14 cm); the other side and the lip unseen
    back = _wall(np.array([0.0, 0.0]), np.array([0.176, 0.0]))
    side = _wall(np.array([0.0, 0.0]), np.array([0.0, 0.14]))
    angle = np.radians(33.0)
    xy = _turned(np.vstack([back, side]), angle)
    diagonal = min_area_rect(xy)
    rect = _wall_rect(xy, diagonal)
    assert sorted(np.round(2 * rect.half, 3)) == [0.14, 0.176]
    along = np.degrees(np.arctan2(rect.axes[0][1], rect.axes[0][0])) % 90.0
    assert abs(along - 33.0) <= 1.0


def test_a_full_rim_keeps_its_minimum_area_rectangle():
    corners = [np.array(p) for p in ([0.0, 0.0], [0.12, 0.0], [0.12, 0.08], [0.0, 0.08])]
    walls = [_wall(corners[i], corners[(i + 1) % 4]) for i in range(4)]
    xy = _turned(np.vstack(walls), np.radians(20.0))
    rect = min_area_rect(xy)
    assert _wall_rect(xy, rect) is rect
