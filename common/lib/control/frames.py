"""The task-frame rule: the one deterministic way the controllers turn an axis into a frame.

It is a controller convention, not general geometry: PosWaypoint reads its 3-vector offsets
in the task frame of its axis, the DMP controllers draw in its x-y plane, and a full
AxisAlign takes its two rotational rows from it. Changing it changes what stored skills mean.

Rule: z is the axis; x is the normalised projection of world_x onto the plane ⟂ z, unless
``|z · world_x| >`` :data:`TASK_FRAME_SWITCH` (z nearly along world_x), then the projection of
world_z; y = z × x. All vectors are in the robot base frame.
"""

from __future__ import annotations

import numpy as np

from common.lib.geometry import cross, normalize

TASK_FRAME_SWITCH = 0.9
"""|axis · world_x| above which :func:`task_frame` builds its x axis from world_z instead."""

_WORLD_X = np.array([1.0, 0.0, 0.0])
_WORLD_Z = np.array([0.0, 0.0, 1.0])


def task_frame(axis: np.ndarray) -> np.ndarray:
    """The frame whose z is ``axis``: a rotation matrix with columns (x, y, z), base frame.

    For axis = world_z the frame is the base frame; for a vertical board facing the robot
    (axis = -world_x) x points up. A zero axis is a ValidationFailedError.
    """
    z = normalize(axis, "task axis")
    seed = _WORLD_Z if abs(float(z @ _WORLD_X)) > TASK_FRAME_SWITCH else _WORLD_X
    x = normalize(seed - (seed @ z) * z, "task frame x")
    y = cross(z, x)
    return np.column_stack((x, y, z))


def plane_basis(axis: np.ndarray) -> np.ndarray:
    """Two orthonormal in-plane directions ⟂ ``axis`` as rows (2×3): task frame x and y."""
    return task_frame(axis)[:, :2].T
