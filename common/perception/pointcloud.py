"""Depth image → points in the robot base frame, per object.

Conventions (see :class:`common.schema.observation.Observation`): ``depth_m`` is metres along
the optical axis (0 = no return), the camera pose is T_base_camera in the OpenCV optical frame,
``segmentation`` holds segment ids (-1 background) and ``labels`` maps id → name.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from common.errors import GroundingError, did_you_mean
from common.schema.observation import Observation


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


@dataclass(frozen=True)
class ObjectCloud:
    """The visible points of one segment, base frame (m)."""

    label: str
    segment_id: int
    points: np.ndarray  # (N, 3)
    pixels: np.ndarray  # (N, 2) integer (u, v) of each point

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
        return self.points.mean(axis=0)


class SceneCloud:
    """Back-projected observation with per-segment access (computed once, reused)."""

    def __init__(self, observation: Observation) -> None:
        self.observation = observation
        self.points = backproject(observation)
        self.labels = dict(observation.labels)

    def segment_ids(self, label: str) -> list[int]:
        """Segment ids whose label is exactly ``label``."""
        return [sid for sid, name in self.labels.items() if name == label]

    def object(self, label: str) -> ObjectCloud:
        """The visible points of the object labelled ``label``; unknown labels are listed."""
        ids = self.segment_ids(label)
        if not ids:
            raise GroundingError(f"no object labelled {label!r} is visible"
                                 + did_you_mean(label, self.labels.values()))
        mask = np.isin(self.observation.segmentation, ids) & np.isfinite(self.points[..., 0])
        vv, uu = np.nonzero(mask)
        if len(vv) == 0:
            raise GroundingError(f"object {label!r} has no depth returns in the view")
        return ObjectCloud(label=label, segment_id=ids[0], points=self.points[vv, uu],
                           pixels=np.column_stack([uu, vv]))

    def mask(self, label: str) -> np.ndarray:
        """(H, W) bool mask of the segment(s) labelled ``label``."""
        return np.isin(self.observation.segmentation, self.segment_ids(label))
