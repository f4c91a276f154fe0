"""Depth image → points in the robot base frame, per object, with normals and area weights.

Conventions (see :class:`common.contracts.observation.Observation`): ``depth_m`` is metres along
the optical axis (0 = no return), the camera pose is T_base_camera in the OpenCV optical frame,
``segmentation`` holds segment ids (-1 background) and ``labels`` maps id → name.

Normals here are *pixel normals*: the cross product of the neighbouring points' differences
in the depth image (one pass over the image, a few milliseconds), oriented toward the camera
and undefined (NaN) where a neighbour lies on another segment or across a depth jump. They
classify regions (upward faces, the face toward the camera). Surface normals reported as
features come from open3d on the local neighbourhood (:mod:`common.lib.perception.normals`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from common.contracts.errors import GroundingError, did_you_mean
from common.contracts.observation import Observation

T = TypeVar("T")

DEPTH_JUMP_FRACTION = 0.03
"""Neighbouring pixels whose depths differ by more than this fraction are not one surface."""

MIN_INCIDENCE_COS = 0.2
"""Area weights treat surfaces seen more obliquely than ~78° as seen at this angle."""


def pixel_rays(observation: Observation) -> np.ndarray:
    """(H, W, 3) camera-frame ray directions with unit z (so ``point = ray · depth``)."""
    k = observation.intrinsics
    u = np.arange(k.width, dtype=np.float64)
    v = np.arange(k.height, dtype=np.float64)
    uu, vv = np.meshgrid(u, v)
    return np.stack([(uu - k.cx) / k.fx, (vv - k.cy) / k.fy, np.ones_like(uu)], axis=-1)


def backproject(observation: Observation) -> np.ndarray:
    """(H, W, 3) base-frame points of every pixel; NaN where there is no depth return."""
    depth = observation.depth_m.astype(np.float64)
    camera_points = pixel_rays(observation) * depth[..., None]
    transform = observation.camera_pose.matrix()
    points = camera_points @ transform[:3, :3].T + transform[:3, 3]
    points[depth <= 0] = np.nan
    return points


def project(observation: Observation, points_base: np.ndarray) -> np.ndarray:
    """(N, 2) pixel coordinates (u, v) of base-frame points (N, 3)."""
    transform = np.linalg.inv(observation.camera_pose.matrix())
    camera = np.asarray(points_base, dtype=np.float64) @ transform[:3, :3].T + transform[:3, 3]
    k = observation.intrinsics
    z = camera[:, 2]
    return np.column_stack([k.fx * camera[:, 0] / z + k.cx, k.fy * camera[:, 1] / z + k.cy])


def lift_pixel(observation: Observation, u: float, v: float, depth_m: float) -> np.ndarray:
    """The base-frame point at pixel (u, v) with the given depth along the optical axis."""
    k = observation.intrinsics
    camera = np.array([(u - k.cx) / k.fx * depth_m, (v - k.cy) / k.fy * depth_m, depth_m])
    transform = observation.camera_pose.matrix()
    return transform[:3, :3] @ camera + transform[:3, 3]


def pixel_normals(
    points: np.ndarray, segmentation: np.ndarray, camera_position: np.ndarray
) -> np.ndarray:
    """(H, W, 3) unit normals from the organised cloud, facing the camera; NaN if undefined.

    Central differences along u and v; a pixel gets no normal when a neighbour is missing,
    belongs to another segment, or lies across a depth jump (an occlusion edge).
    """
    normals = np.full(points.shape, np.nan)
    centre = points[1:-1, 1:-1]
    left, right = points[1:-1, :-2], points[1:-1, 2:]
    up, down = points[:-2, 1:-1], points[2:, 1:-1]
    seg = segmentation[1:-1, 1:-1]
    same = (
        (segmentation[1:-1, :-2] == seg)
        & (segmentation[1:-1, 2:] == seg)
        & (segmentation[:-2, 1:-1] == seg)
        & (segmentation[2:, 1:-1] == seg)
    )
    range_c = np.linalg.norm(centre - camera_position, axis=-1)
    limit = DEPTH_JUMP_FRACTION * range_c
    for a, b in ((left, right), (up, down)):
        same &= np.linalg.norm(b - a, axis=-1) < 2 * limit
    with np.errstate(invalid="ignore"):
        n = np.cross(right - left, down - up)
        norm = np.linalg.norm(n, axis=-1)
        ok = same & np.isfinite(norm) & (norm > 1e-12)
        n = n / norm[..., None]
        toward = (camera_position - centre) * n
        flip = toward.sum(axis=-1) < 0
    n[flip] *= -1.0
    n[~ok] = np.nan
    normals[1:-1, 1:-1] = n
    return normals


def area_weights(
    points: np.ndarray, normals: np.ndarray, camera_position: np.ndarray
) -> np.ndarray:
    """(N,) relative surface area each pixel's point stands for: range² / cos(incidence).

    Averages weighted by these do not favour the parts of an object nearer the camera or
    seen face-on. Points without a normal count as seen at 60°.
    """
    view = points - camera_position
    distance = np.linalg.norm(view, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.abs((view * normals).sum(axis=-1)) / distance
    cos = np.where(np.isfinite(cos), cos, 0.5)
    return distance**2 / np.maximum(cos, MIN_INCIDENCE_COS)


@dataclass(frozen=True)
class ObjectCloud:
    """The visible points of one object, base frame (m).

    ``normals`` are pixel normals (NaN where undefined) facing the camera; ``weights`` are
    relative surface areas (see :func:`area_weights`); ``camera`` is the camera position.
    """

    label: str
    segment_id: int
    points: np.ndarray  # (N, 3)
    pixels: np.ndarray  # (N, 2) integer (u, v) of each point
    normals: np.ndarray  # (N, 3)
    weights: np.ndarray  # (N,)
    camera: np.ndarray  # (3,)

    @property
    def minimum(self) -> np.ndarray:
        return self.points.min(axis=0)

    @property
    def maximum(self) -> np.ndarray:
        return self.points.max(axis=0)

    @property
    def extent(self) -> np.ndarray:
        """Axis-aligned size of the visible points (m)."""
        return self.maximum - self.minimum

    @property
    def centroid(self) -> np.ndarray:
        """Area-weighted mean of the visible points (m)."""
        return np.average(self.points, axis=0, weights=self.weights)

    def __len__(self) -> int:
        return len(self.points)


class SceneCloud:
    """Back-projected observation with per-segment access (computed once, reused)."""

    def __init__(self, observation: Observation) -> None:
        self.observation = observation
        self.points = backproject(observation)
        self.labels = dict(observation.labels)
        self.camera = np.asarray(observation.camera_pose.position, dtype=float)
        self._objects: dict[str, ObjectCloud] = {}
        self.memo: dict[tuple, object] = {}
        """Results derived from this observation, kept by the functions that compute them."""

    def memoised(self, key: tuple, compute: Callable[[], T]) -> T:
        """``compute()``, computed once per scene and ``key`` and kept in :attr:`memo`."""
        if key not in self.memo:
            self.memo[key] = compute()
        return self.memo[key]  # type: ignore[return-value]

    def segment_ids(self, label: str) -> list[int]:
        """Segment ids whose label is exactly ``label``."""
        return [sid for sid, name in self.labels.items() if name == label]

    def object(self, label: str) -> ObjectCloud:
        """The visible points of the object labelled ``label``; unknown labels are listed."""
        if label in self._objects:
            return self._objects[label]
        ids = self.segment_ids(label)
        if not ids:
            raise GroundingError(
                f"no object labelled {label!r} is visible"
                + did_you_mean(label, self.labels.values())
            )
        mask = np.isin(self.observation.segmentation, ids) & np.isfinite(self.points[..., 0])
        vv, uu = np.nonzero(mask)
        if len(vv) == 0:
            raise GroundingError(f"object {label!r} has no depth returns in the view")
        points = self.points[vv, uu]
        normals = self._normals_at(vv, uu)
        cloud = ObjectCloud(
            label=label,
            segment_id=ids[0],
            points=points,
            pixels=np.column_stack([uu, vv]),
            normals=normals,
            weights=area_weights(points, normals, self.camera),
            camera=self.camera,
        )
        self._objects[label] = cloud
        return cloud

    def _normals_at(self, vv: np.ndarray, uu: np.ndarray) -> np.ndarray:
        """Pixel normals of the given pixels, computed in their bounding window only."""
        height, width = self.points.shape[:2]
        v0, v1 = max(int(vv.min()) - 2, 0), min(int(vv.max()) + 3, height)
        u0, u1 = max(int(uu.min()) - 2, 0), min(int(uu.max()) + 3, width)
        window = pixel_normals(
            self.points[v0:v1, u0:u1], self.observation.segmentation[v0:v1, u0:u1], self.camera
        )
        return window[vv - v0, uu - u0]

    def mask(self, label: str) -> np.ndarray:
        """(H, W) bool mask of the segment(s) labelled ``label``."""
        return np.isin(self.observation.segmentation, self.segment_ids(label))
