"""Rotations, quaternions and vector utilities (common.lib.geometry)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from common.contracts.errors import ValidationFailedError
from common.lib.geometry import (
    arrays_to_pose,
    clip_norm,
    matrix_to_quat,
    matrix_to_rotvec,
    normalize,
    pose_to_arrays,
    quat_multiply,
    quat_to_matrix,
    rotation_about,
    rotation_angle,
    rotvec_to_matrix,
    signed_angle_about,
    skew,
    vector_norm,
    wrap_angle,
)
from tests.support.strategies import unit_vectors

unit_vector = unit_vectors()
angles = st.floats(-math.pi + 1e-6, math.pi - 1e-6)


def test_a_zero_vector_has_no_direction():
    with pytest.raises(ValidationFailedError, match="no direction"):
        normalize(np.array([0.0, 1e-12, 0.0]))


@given(unit_vector, unit_vector)
def test_skew_is_the_cross_product(a, b):
    np.testing.assert_allclose(skew(a) @ b, np.cross(a, b), atol=1e-12)


@given(unit_vector, angles)
def test_rotation_vector_round_trip_and_angle(axis, angle):
    rotation = rotation_about(axis, angle)
    np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(rotvec_to_matrix(matrix_to_rotvec(rotation)), rotation, atol=1e-9)
    assert rotation_angle(rotation) == pytest.approx(abs(angle), abs=1e-9)


def test_rotation_about_z_by_a_quarter_turn_takes_x_to_y():
    np.testing.assert_allclose(
        rotation_about(np.array([0, 0, 1.0]), math.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-12
    )


@given(unit_vector, angles, unit_vector, angles)
def test_quaternion_product_matches_matrix_product(axis_a, angle_a, axis_b, angle_b):
    ra, rb = rotation_about(axis_a, angle_a), rotation_about(axis_b, angle_b)
    qa, qb = matrix_to_quat(ra), matrix_to_quat(rb)
    assert qa[0] >= 0.0
    np.testing.assert_allclose(quat_to_matrix(quat_multiply(qa, qb)), ra @ rb, atol=1e-9)


def test_pose_arrays_round_trip():
    rotation = rotation_about(np.array([1.0, 2.0, 3.0]), 0.7)
    position, back = pose_to_arrays(arrays_to_pose(np.array([0.1, -0.2, 0.3]), rotation))
    np.testing.assert_allclose(position, [0.1, -0.2, 0.3])
    np.testing.assert_allclose(back, rotation, atol=1e-9)


def test_signed_angle_about_follows_the_right_hand_rule():
    x, y, z = np.eye(3)
    assert signed_angle_about(x, y, z) == pytest.approx(math.pi / 2)
    assert signed_angle_about(y, x, z) == pytest.approx(-math.pi / 2)
    assert signed_angle_about(x + z, y + 5 * z, z) == pytest.approx(math.pi / 2)
    assert signed_angle_about(z, x, z) == 0.0  # projection vanishes


def test_wrap_angle_and_clip_norm():
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    np.testing.assert_allclose(clip_norm(np.array([3.0, 4.0]), 1.0), [0.6, 0.8])
    np.testing.assert_allclose(clip_norm(np.array([0.3, 0.4]), 1.0), [0.3, 0.4])


def test_vector_norm_is_numpys_norm_to_the_bit():
    # the control tick uses it in place of np.linalg.norm: any difference would move robots
    rng = np.random.default_rng(7)
    for size in range(8):
        for _ in range(500):
            v = rng.normal(size=size) * 10.0 ** rng.integers(-9, 5)
            for value in (v, v[::-1], tuple(v), v.astype(np.float32)):
                assert vector_norm(value) == float(np.linalg.norm(np.asarray(value, float)))
    matrix = rng.normal(size=(4, 3))
    assert vector_norm(matrix) == float(np.linalg.norm(matrix))
    assert vector_norm(np.zeros(0)) == 0.0
