"""open3d normals near a point, mode seeking over faces, plane fits (synthetic clouds)."""

from __future__ import annotations

import numpy as np

from common.lib.perception.normals import (
    dominant_direction,
    fit_plane,
    flat_normal,
    local_normal,
)
from common.lib.perception.shapes import angle_between

CAMERA = np.array([1.25, 0.45, 0.85])


def grid(origin, u, v, nu, nv, step=0.002):
    i, j = np.meshgrid(np.arange(nu), np.arange(nv))
    return origin + step * (i.reshape(-1, 1) * u + j.reshape(-1, 1) * v)


def test_local_normal_on_a_panel_with_a_handle_in_front():
    normal = np.array([np.cos(1.2), np.sin(1.2), 0.0])  # a drawer front facing the camera side
    across = np.array([-normal[1], normal[0], 0.0])
    up = np.array([0.0, 0.0, 1.0])
    panel = grid(np.array([0.6, 0.0, 0.02]) - 0.1 * across, across, up, 100, 60)
    handle_front = grid(
        np.array([0.6, 0.0, 0.082]) - 0.05 * across + 0.02 * normal, across, up, 50, 8
    )
    handle_top = grid(np.array([0.6, 0.0, 0.098]) - 0.05 * across, across, normal, 50, 10)
    at = np.array([0.6, 0.0, 0.075])  # in the handle's shadow: few panel points right here
    points = np.vstack([panel[np.abs(panel[:, 2] - 0.082) > 0.015], handle_front, handle_top])
    estimate = local_normal(points, at, CAMERA)
    assert estimate is not None
    assert np.degrees(angle_between(estimate.normal, normal)) < 0.5
    assert estimate.normal @ (CAMERA - at) > 0  # out of the surface, toward the camera


def test_local_normal_orients_toward_the_camera_and_needs_points():
    board = grid(np.array([0.4, -0.1, 0.01]), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), 80, 80)
    estimate = local_normal(board, np.array([0.48, -0.02, 0.01]), CAMERA)
    assert np.degrees(angle_between(estimate.normal, [0, 0, 1])) < 0.1
    assert local_normal(board, np.array([2.0, 2.0, 2.0]), CAMERA) is None


def test_dominant_direction_prefers_the_majority_face():
    rng = np.random.default_rng(0)
    front = np.tile([1.0, 0.0, 0.0], (300, 1)) + rng.normal(0, 0.02, (300, 3))
    top = np.tile([0.0, 0.0, 1.0], (200, 1))
    vectors = np.vstack([front, top])
    vectors /= np.linalg.norm(vectors, axis=1, keepdims=True)
    direction, agreeing = dominant_direction(vectors)
    assert np.degrees(angle_between(direction, [1, 0, 0])) < 1.0
    assert agreeing[:300].all() and not agreeing[300:].any()
    assert dominant_direction(np.full((3, 3), np.nan)) is None


def test_fit_plane_finds_the_table_under_clutter():
    rng = np.random.default_rng(1)
    table = np.column_stack([rng.uniform(0, 1, (2000, 2)), np.zeros(2000)])
    clutter = rng.uniform([0.3, 0.3, 0.02], [0.5, 0.5, 0.2], (500, 3))
    plane = fit_plane(np.vstack([table, clutter]), CAMERA, tolerance_m=0.002)
    assert plane is not None
    assert np.degrees(angle_between(plane.normal, [0, 0, 1])) < 0.5
    assert abs(plane.offset) < 1e-3
    assert len(plane.inliers) >= 2000


def test_flat_normal_of_a_noisy_tilted_board_with_flying_pixels():
    tilt = np.radians(13.0)
    normal = np.array([-np.sin(tilt), 0.0, np.cos(tilt)])
    u, v = np.array([np.cos(tilt), 0.0, np.sin(tilt)]), np.array([0.0, 1.0, 0.0])
    rng = np.random.default_rng(0)
    board = grid(np.array([0.45, -0.08, 0.04]), u, v, 40, 40, step=0.004)
    board = board + rng.normal(0.0, 0.003, (len(board), 1)) * normal  # depth noise of 3 mm
    flying = board[:100] + rng.uniform(0.01, 0.05, (100, 1)) * (CAMERA - board[:100])
    at = board.mean(axis=0)
    estimate = flat_normal(np.vstack([board, flying]), at, CAMERA)
    assert estimate is not None
    assert angle_between(estimate.normal, normal) < np.radians(1.0)


def test_flat_normal_refuses_two_surfaces_and_a_plane_missing_the_point():
    floor = grid(np.array([0.4, -0.05, 0.0]), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), 30, 30)
    wall = grid(np.array([0.4, -0.05, 0.0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0]), 30, 30)
    assert flat_normal(np.vstack([floor, wall]), floor.mean(axis=0), CAMERA) is None
    assert flat_normal(floor, floor.mean(axis=0) + np.array([0, 0, 0.02]), CAMERA) is None
