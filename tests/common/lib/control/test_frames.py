"""The task-frame rule the controllers share (common.lib.control.frames)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from common.contracts.errors import ValidationFailedError
from common.lib.control.frames import TASK_FRAME_SWITCH, plane_basis, task_frame

unit_vectors = (
    st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1))
    .filter(lambda v: np.linalg.norm(v) > 0.1)
    .map(lambda v: np.array(v) / np.linalg.norm(v))
)


@given(unit_vectors)
def test_task_frame_is_a_rotation_whose_z_is_the_axis(axis):
    frame = task_frame(axis)
    np.testing.assert_allclose(frame.T @ frame, np.eye(3), atol=1e-12)
    assert np.linalg.det(frame) == pytest.approx(1.0)
    np.testing.assert_allclose(frame[:, 2], axis, atol=1e-12)


@given(unit_vectors)
def test_task_frame_x_follows_the_documented_rule(axis):
    frame = task_frame(axis)
    seed = np.array([0.0, 0.0, 1.0]) if abs(axis[0]) > TASK_FRAME_SWITCH else np.eye(3)[0]
    expected = seed - (seed @ axis) * axis
    np.testing.assert_allclose(frame[:, 0], expected / np.linalg.norm(expected), atol=1e-9)


def test_task_frame_of_world_z_is_the_base_frame_and_a_board_facing_the_robot_has_x_up():
    np.testing.assert_allclose(task_frame(np.array([0.0, 0.0, 1.0])), np.eye(3), atol=1e-12)
    board = task_frame(np.array([-1.0, 0.0, 0.0]))
    np.testing.assert_allclose(board[:, 0], [0.0, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(board[:, 1], [0.0, 1.0, 0.0], atol=1e-12)


def test_a_zero_axis_has_no_task_frame():
    with pytest.raises(ValidationFailedError, match="task axis"):
        task_frame(np.zeros(3))


@given(unit_vectors)
def test_the_plane_basis_is_the_task_frame_x_and_y(axis):
    basis = plane_basis(axis)
    np.testing.assert_allclose(basis, task_frame(axis)[:, :2].T)
    np.testing.assert_allclose(basis @ axis, [0.0, 0.0], atol=1e-12)
