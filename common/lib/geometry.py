"""Rotations, quaternions and small vector utilities (numpy).

Conventions: right-handed frames; rotation matrices map frame coordinates to base coordinates
(their columns are the frame's axes expressed in the base frame); quaternions are (w, x, y, z)
with w ≥ 0 on output; angles in radians; a rotation vector is axis · angle (rad).

The controllers' rule that turns an axis into a full frame lives with them:
:mod:`common.lib.control.frames`.
"""

from __future__ import annotations

import math

import numpy as np

from common.contracts.base import Pose
from common.contracts.errors import ValidationFailedError

EPS = 1e-9
"""Below this norm a vector has no direction."""
_FLOAT64 = np.dtype(np.float64)


def vector_norm(vector: object) -> float:
    """Euclidean norm of a vector of floats: ``np.linalg.norm``'s value (the square root of
    ``v · v`` in float64) without its per-call overhead of a few µs, which the 50 Hz control
    tick pays thousands of times a second."""
    if (
        type(vector) is np.ndarray
        and vector.dtype is _FLOAT64
        and vector.ndim == 1
        and vector.flags.c_contiguous
    ):
        return math.sqrt(vector.dot(vector))
    array = np.asarray(vector, dtype=float).ravel(order="K")  # np.linalg.norm's order
    return math.sqrt(array.dot(array))


def as_vec3(value: object, what: str = "vector") -> np.ndarray:
    """A finite float 3-vector, or a ValidationFailedError naming ``what`` and the value."""
    array = np.asarray(value, dtype=float).reshape(-1)
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise ValidationFailedError(f"{what} must be three finite numbers, got {value!r}")
    return array


def normalize(vector: np.ndarray, what: str = "vector") -> np.ndarray:
    """``vector / |vector|``; a zero vector is a ValidationFailedError naming ``what``."""
    v = np.asarray(vector, dtype=float)
    norm = vector_norm(v)
    if not np.isfinite(norm) or norm < EPS:
        raise ValidationFailedError(f"{what} has no direction (norm {norm:.3g})")
    return v / norm


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (``np.cross`` costs ~25 µs a call; this runs per tick)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def skew(v: np.ndarray) -> np.ndarray:
    """The 3×3 matrix ``[v]×`` with ``skew(v) @ u == np.cross(v, u)``."""
    x, y, z = np.asarray(v, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rotation_about(axis: np.ndarray, angle_rad: float) -> np.ndarray:
    """Rotation matrix of ``angle_rad`` about the unit ``axis`` (right-hand rule, Rodrigues)."""
    k = normalize(axis, "rotation axis")
    kx = skew(k)
    return np.eye(3) + np.sin(angle_rad) * kx + (1.0 - np.cos(angle_rad)) * (kx @ kx)


def rotvec_to_matrix(rotvec: np.ndarray) -> np.ndarray:
    """Rotation matrix of a rotation vector (axis · angle, rad); zero → identity."""
    rv = np.asarray(rotvec, dtype=float)
    angle = vector_norm(rv)
    if angle < EPS:
        return np.eye(3) + skew(rv)
    return rotation_about(rv / angle, angle)


def matrix_to_rotvec(rotation: np.ndarray) -> np.ndarray:
    """Rotation vector (axis · angle, angle in [0, π]) of a rotation matrix."""
    quat = matrix_to_quat(rotation)
    w, xyz = quat[0], quat[1:]
    s = vector_norm(xyz)
    if s < EPS:
        return 2.0 * xyz  # small-angle limit, w ≈ 1
    return xyz / s * (2.0 * np.arctan2(s, w))


def quat_to_matrix(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix of a quaternion (w, x, y, z); it need not be normalised."""
    return Pose(position=(0.0, 0.0, 0.0), quaternion=tuple(float(q) for q in quat)).rotation()


def matrix_to_quat(rotation: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z), w ≥ 0, of the rotation nearest to ``rotation``."""
    matrix = np.eye(4)
    matrix[:3, :3] = rotation
    return np.array(Pose.from_matrix(matrix).quaternion)


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a ⊗ b`` (apply ``b`` first, then ``a``)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
    )


def pose_to_arrays(pose: Pose) -> tuple[np.ndarray, np.ndarray]:
    """``(position (3,), rotation (3, 3))`` of a pose."""
    return np.array(pose.position, dtype=float), pose.rotation()


def arrays_to_pose(position: np.ndarray, rotation: np.ndarray) -> Pose:
    """A :class:`Pose` from a position (m) and a rotation matrix."""
    quat = matrix_to_quat(rotation)
    return Pose(
        position=(float(position[0]), float(position[1]), float(position[2])),
        quaternion=(float(quat[0]), float(quat[1]), float(quat[2]), float(quat[3])),
    )


def signed_angle_about(a: np.ndarray, b: np.ndarray, about: np.ndarray) -> float:
    """Angle (rad, in (-π, π]) that turns ``a`` onto ``b`` about ``about`` (right-hand rule).

    Both vectors are projected onto the plane ⟂ ``about`` first; if either projection
    vanishes the angle is 0.
    """
    k = normalize(about, "rotation axis")
    pa = a - (a @ k) * k
    pb = b - (b @ k) * k
    if vector_norm(pa) < EPS or vector_norm(pb) < EPS:
        return 0.0
    return float(np.arctan2(cross(pa, pb) @ k, pa @ pb))


def wrap_angle(angle_rad: float) -> float:
    """An angle wrapped into (-π, π]."""
    wrapped = (angle_rad + np.pi) % (2.0 * np.pi) - np.pi
    return float(np.pi if wrapped == -np.pi else wrapped)


def clip_norm(vector: np.ndarray, limit: float) -> np.ndarray:
    """``vector`` scaled down (direction kept) so that its norm is at most ``limit``."""
    norm = vector_norm(vector)
    return vector * (limit / norm) if norm > limit > 0.0 else np.asarray(vector, dtype=float)


def rotation_angle(rotation: np.ndarray) -> float:
    """The angle (rad, in [0, π]) of a rotation matrix."""
    return vector_norm(matrix_to_rotvec(rotation))
