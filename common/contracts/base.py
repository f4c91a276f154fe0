"""Base model, numpy-array field type and small geometric value types shared by every schema.

Frames: unless a name says otherwise, positions are metres and directions unit vectors in the
robot base frame (right-handed, z up, x pointing away from the robot into the workspace).
Quaternions are (w, x, y, z).
"""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PlainSerializer,
    PlainValidator,
    WithJsonSchema,
)

from common.contracts.errors import SchemaError


def _as_ndarray(value: Any) -> np.ndarray:
    if isinstance(value, np.ndarray):
        return value
    try:
        return np.asarray(value)
    except (TypeError, ValueError) as exc:  # pragma: no cover - numpy rarely refuses
        raise SchemaError(f"cannot convert {type(value).__name__} to an array: {exc}") from exc


def _dump_ndarray(value: np.ndarray, info: Any) -> Any:
    # msgpack carries arrays as typed binary (see common.contracts.codec); JSON gets nested lists.
    return value if info.mode == "python" else value.tolist()


NDArray = Annotated[
    np.ndarray,
    PlainValidator(_as_ndarray),
    PlainSerializer(_dump_ndarray, when_used="always"),
    WithJsonSchema({"type": "array", "description": "n-dimensional numeric array"}),
]
"""A numpy array field: typed binary on the bus, nested lists in JSON."""

Vec3 = tuple[float, float, float]
"""Three floats; a position in metres or a direction, in the frame the field name states."""

Quat = tuple[float, float, float, float]

VERSION_MAX = 2**31 - 1
"""The largest artifact version (or attempt, or point) a message may name."""

Version = Annotated[int, Field(ge=1, le=VERSION_MAX)]
"""A 1-based artifact version (or attempt, or re-observation point)."""
"""Unit quaternion (w, x, y, z)."""


def _deep_equal(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (
            isinstance(a, np.ndarray)
            and isinstance(b, np.ndarray)
            and a.dtype == b.dtype
            and np.array_equal(a, b)
        )
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_deep_equal(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return len(a) == len(b) and all(_deep_equal(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


class Model(BaseModel):
    """Base of every gta2 schema: strict about unknown fields, array-aware equality."""

    model_config = ConfigDict(extra="forbid", arbitrary_types_allowed=True, frozen=False)

    def __eq__(self, other: object) -> bool:
        if type(self) is not type(other):
            return NotImplemented
        assert isinstance(other, BaseModel)
        return _deep_equal(self.model_dump(), other.model_dump())

    __hash__ = None  # type: ignore[assignment]


class Pose(Model):
    """A rigid transform: ``position`` in metres and ``quaternion`` (w, x, y, z)."""

    position: Vec3
    quaternion: Quat = (1.0, 0.0, 0.0, 0.0)

    def matrix(self) -> np.ndarray:
        """The 4×4 homogeneous matrix of this pose."""
        w, x, y, z = self.quaternion
        n = np.sqrt(w * w + x * x + y * y + z * z)
        w, x, y, z = w / n, x / n, y / n, z / n
        rotation = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )
        out = np.eye(4)
        out[:3, :3] = rotation
        out[:3, 3] = self.position
        return out

    def rotation(self) -> np.ndarray:
        """The 3×3 rotation matrix of this pose."""
        return self.matrix()[:3, :3]

    @classmethod
    def from_matrix(cls, matrix: np.ndarray) -> Pose:
        """Build a pose from a 4×4 homogeneous matrix (nearest rotation, w ≥ 0)."""
        m = np.asarray(matrix, dtype=float)
        r = m[:3, :3]
        # Bar-Itzhack: the quaternion is the dominant eigenvector of this symmetric matrix,
        # which is robust for every rotation (no branch on the trace).
        (xx, xy, xz), (yx, yy, yz), (zx, zy, zz) = r
        k = (
            np.array(
                [
                    [xx - yy - zz, yx + xy, zx + xz, zy - yz],
                    [yx + xy, yy - xx - zz, zy + yz, xz - zx],
                    [zx + xz, zy + yz, zz - xx - yy, yx - xy],
                    [zy - yz, xz - zx, yx - xy, xx + yy + zz],
                ]
            )
            / 3.0
        )
        _, vectors = np.linalg.eigh(k)
        x, y, z, w = vectors[:, -1]
        if w < 0:
            x, y, z, w = -x, -y, -z, -w
        t = m[:3, 3]
        return cls(
            position=(float(t[0]), float(t[1]), float(t[2])),
            quaternion=(float(w), float(x), float(y), float(z)),
        )
