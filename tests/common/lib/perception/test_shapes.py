"""Geometric fits on synthetic shapes: rectangles, circles, spheres, ellipsoids, directions."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from common.lib.perception.shapes import (
    angle_between,
    calipers,
    fit_circle,
    fit_resting_sphere,
    fit_sphere,
    fit_upright_ellipsoid,
    hull_area,
    min_area_rect,
    principal_direction,
)


def rectangle_points(center, half, yaw, n=400, seed=0):
    rng = np.random.default_rng(seed)
    local = rng.uniform(-1, 1, (n, 2)) * half
    local[:4] = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * half  # the corners
    c, s = np.cos(yaw), np.sin(yaw)
    return local @ np.array([[c, s], [-s, c]]) + center


@settings(max_examples=40, deadline=None)
@given(
    cx=st.floats(-1, 1),
    cy=st.floats(-1, 1),
    hx=st.floats(0.01, 0.3),
    hy=st.floats(0.01, 0.3),
    yaw=st.floats(-np.pi, np.pi),
)
def test_min_area_rect_recovers_a_rotated_rectangle(cx, cy, hx, hy, yaw):
    rect = min_area_rect(rectangle_points(np.array([cx, cy]), np.array([hx, hy]), yaw))
    assert rect is not None
    np.testing.assert_allclose(rect.center, [cx, cy], atol=1e-6)
    np.testing.assert_allclose(np.sort(rect.half), np.sort([hx, hy]), atol=1e-6)
    assert abs(rect.axes[0] @ rect.axes[1]) < 1e-9
    (ax, ay), (bx, by) = rect.axes
    assert ax * by - ay * bx > 0  # right-handed


@settings(max_examples=20, deadline=None)
@given(hx=st.floats(0.01, 300.0), hy=st.floats(0.01, 300.0), yaw=st.floats(-np.pi, np.pi))
def test_hull_area_of_a_rotated_rectangle_and_of_too_few_points(hx, hy, yaw):
    """Any units (metres, pixels): the hull of a filled rectangle's points is the rectangle."""
    points = rectangle_points(np.array([5.0, -3.0]), np.array([hx, hy]), yaw)
    assert hull_area(points) == pytest.approx(4 * hx * hy, rel=1e-4)
    assert hull_area(points[:2]) == 0.0


def test_min_area_rect_side_midpoint_and_degenerate_input():
    rect = min_area_rect(rectangle_points(np.zeros(2), np.array([0.2, 0.1]), 0.0))
    midpoint, normal = rect.side_midpoint(np.array([0.1, 1.0]))
    np.testing.assert_allclose(midpoint, [0.0, 0.1], atol=1e-9)
    np.testing.assert_allclose(normal, [0.0, 1.0], atol=1e-9)
    assert min_area_rect(np.array([[0.0, 0.0], [1.0, 1.0]])) is None
    assert min_area_rect(np.array([[0.0, 0.0]] * 5)) is None


def test_fit_circle_on_an_arc():
    angles = np.linspace(0.2, 2.5, 50)
    xy = np.column_stack([0.3 + 0.05 * np.cos(angles), -0.2 + 0.05 * np.sin(angles)])
    centre, radius = fit_circle(xy)
    np.testing.assert_allclose(centre, [0.3, -0.2], atol=1e-9)
    assert abs(radius - 0.05) < 1e-9


def sphere_cap(center, radius, n=600, seed=1, min_polar=0.0, max_polar=2.0):
    rng = np.random.default_rng(seed)
    polar = rng.uniform(min_polar, max_polar, n)
    azimuth = rng.uniform(0, 2 * np.pi, n)
    unit = np.column_stack(
        [np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth), np.cos(polar)]
    )
    return center + radius * unit


def test_fit_sphere_ignores_a_second_smaller_sphere():
    body = sphere_cap(np.array([0.5, 0.1, 0.03]), 0.03, n=700)
    head = sphere_cap(np.array([0.525, 0.1, 0.06]), 0.018, n=250, seed=2)
    fit = fit_sphere(np.vstack([body, head]), tolerance_m=0.002, max_radius_m=0.1)
    assert fit is not None
    # head points where the spheres meet are inliers too: sub-millimetre, not exact
    np.testing.assert_allclose(fit.center, [0.5, 0.1, 0.03], atol=1e-4)
    assert abs(fit.radius - 0.03) < 1e-4
    assert 0.7 < fit.inlier_fraction < 0.8
    assert fit.rms < 2e-4


def test_a_resting_sphere_refit_recovers_a_noisy_cap_seen_from_one_side():
    """A cap seen by a camera above one side, depth noise along the rays: the free fit trades
    radius against centre; touching the table at z = 0 pins them."""
    center, radius = np.array([0.5, 0.1, 0.03]), 0.03
    cap = sphere_cap(center, radius, n=800, seed=5, max_polar=1.2)
    camera = np.array([0.0, 0.1, 0.9])
    rays = (cap - camera) / np.linalg.norm(cap - camera, axis=1, keepdims=True)
    noisy = cap + rays * np.random.default_rng(6).normal(0.0, 0.002, (len(cap), 1))
    free = fit_sphere(noisy, tolerance_m=0.006, max_radius_m=0.1)
    assert free is not None
    resting = fit_resting_sphere(noisy, free, support_z=0.0)
    assert resting.center[2] == pytest.approx(resting.radius)
    assert np.linalg.norm(resting.center - center) < 0.002
    assert np.linalg.norm(resting.center - center) < np.linalg.norm(free.center - center)


def test_fit_sphere_on_a_box_has_a_large_rms():
    rng = np.random.default_rng(3)
    faces = []
    for axis in range(3):
        face = rng.uniform(-0.02, 0.02, (300, 3))
        face[:, axis] = 0.02
        faces.append(face)
    fit = fit_sphere(np.vstack(faces), tolerance_m=0.002, max_radius_m=0.05)
    assert fit is None or fit.rms > 0.0007 or fit.inlier_fraction < 0.5


def test_fit_upright_ellipsoid_recovers_a_lying_lemon():
    rng = np.random.default_rng(4)
    unit = rng.normal(size=(800, 3))
    unit /= np.linalg.norm(unit, axis=1, keepdims=True)
    unit = unit[unit[:, 0] + unit[:, 2] > -0.3]  # one side only, as a camera sees it
    yaw = 0.7
    rotation = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    points = (unit * [0.036, 0.026, 0.026]) @ rotation.T + [0.55, -0.1, 0.026]
    fit = fit_upright_ellipsoid(points)
    assert fit is not None
    np.testing.assert_allclose(fit.center, [0.55, -0.1, 0.026], atol=1e-6)
    np.testing.assert_allclose(np.sort(fit.semi_axes), [0.026, 0.026, 0.036], atol=1e-6)
    assert fit.rms < 1e-6


def test_principal_direction_and_angles():
    t = np.linspace(-1, 1, 100)[:, None]
    points = t * np.array([[0.0, 3.0, 4.0]]) / 5 + np.random.default_rng(5).normal(
        0, 1e-3, (100, 3)
    )
    direction, linearity = principal_direction(points)
    assert angle_between(np.abs(direction), [0.0, 0.6, 0.8]) < 0.01
    assert linearity > 0.99
    assert principal_direction(np.zeros((1, 3))) is None
    assert abs(angle_between([1, 0, 0], [0, 2, 0]) - np.pi / 2) < 1e-12


def test_calipers_tell_a_square_from_a_circle():
    square = calipers(rectangle_points([0.3, 0.1], np.array([0.02, 0.02]), 0.4))
    assert square.width_m == pytest.approx(0.04, abs=1e-6)
    assert square.length_m == pytest.approx(0.04 * np.sqrt(2), abs=1e-6)
    assert abs(np.sin(2 * (square.width_yaw - 0.4))) < 1e-4  # across one side or the other
    angles = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    circle = calipers(0.03 * np.column_stack([np.cos(angles), np.sin(angles)]))
    assert circle.roundness > 0.99 and square.roundness == pytest.approx(1 / np.sqrt(2), abs=1e-6)
    bar = calipers(rectangle_points([0, 0], np.array([0.1, 0.01]), 1.0))
    assert bar.width_m == pytest.approx(0.02, abs=1e-6)
    assert bar.width_yaw == pytest.approx(1.0 + np.pi / 2, abs=1e-4)
