"""Rigid registration of an object's points between two views (open3d ICP)."""

from __future__ import annotations

import numpy as np
import pytest

from common.lib.geometry import rotation_about
from common.lib.perception.registration import rigid_motion


def box_surface(half=(0.05, 0.03, 0.04), n=4000, seed=0) -> np.ndarray:
    """Points on the top and two side faces of a box (what a camera sees of it), m."""
    rng = np.random.default_rng(seed)
    hx, hy, hz = half
    top = np.column_stack([rng.uniform(-hx, hx, n), rng.uniform(-hy, hy, n), np.full(n, hz)])
    front = np.column_stack([np.full(n, hx), rng.uniform(-hy, hy, n), rng.uniform(-hz, hz, n)])
    side = np.column_stack([rng.uniform(-hx, hx, n), np.full(n, -hy), rng.uniform(-hz, hz, n)])
    return np.vstack([top, front, side]) + np.array([0.5, 0.1, 0.04])


def test_a_slide_and_turn_about_the_vertical_is_recovered_from_a_rough_guess():
    before = box_surface()
    turn = rotation_about(np.array([0.0, 0.0, 1.0]), np.radians(20))
    centre = before.mean(axis=0)
    after = (before - centre) @ turn.T + centre + [0.04, -0.03, 0.0]
    guess = after.mean(axis=0) - before.mean(axis=0) + [0.01, 0.01, 0.0]
    motion = rigid_motion(before, after, guess)
    assert motion is not None and motion.fitness > 0.9
    corner = np.array([0.55, 0.13, 0.08])
    expected = turn @ (corner - centre) + centre + [0.04, -0.03, 0.0]
    np.testing.assert_allclose(motion.point(corner), expected, atol=2e-3)
    np.testing.assert_allclose(motion.direction([1.0, 0.0, 0.0]), turn[:, 0], atol=0.02)


def test_a_half_hidden_view_still_registers_on_what_it_shares():
    before = box_surface()
    after = before + np.array([0.03, 0.0, 0.0])
    shown = after[after[:, 1] < 0.1]  # the arm hides half of it
    motion = rigid_motion(before, shown, shown.mean(axis=0) - before.mean(axis=0))
    assert motion is not None
    for corner in ([0.55, 0.13, 0.08], [0.45, 0.07, 0.0], [0.5, 0.1, 0.08]):
        np.testing.assert_allclose(motion.point(corner), np.add(corner, [0.03, 0, 0]), atol=3e-3)


@pytest.mark.parametrize("case", ["too few points", "tilted"])
def test_no_motion_when_the_views_cannot_tell_it(case):
    before = box_surface()
    if case == "too few points":
        assert rigid_motion(before, before[:5], np.zeros(3)) is None
        return
    tilt = rotation_about(np.array([1.0, 0.0, 0.0]), np.radians(30))
    centre = before.mean(axis=0)
    after = (before - centre) @ tilt.T + centre
    assert rigid_motion(before, after, np.zeros(3)) is None
