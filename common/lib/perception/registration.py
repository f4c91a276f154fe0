"""How an object moved between two views: rigid registration of its points (open3d ICP).

:func:`rigid_motion` aligns an object's points in an earlier view with its points in a new
one, starting from a guessed translation, in passes from a wide correspondence distance to
a tight one. Partial views register on what they share, so the motion holds for the
parts the new view does not show: a keypoint measured on a half-hidden object can be
checked against where the motion puts it. Objects on a table slide and turn about the
vertical; a registration that tilts one further than :data:`MAX_TILT_DEG` is no motion of it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d

CORRESPONDENCE_M = (0.05, 0.015, 0.006)
"""Correspondence distances of the passes, coarse to fine (m): the last one, about twice the
depth noise, keeps the points the new view does not show from pulling the object toward
what it does."""
MAX_POINTS = 3000
"""Points per cloud registered (an even subsample): enough for an object, fast."""
MAX_TILT_DEG = 10.0
MIN_FITNESS = 0.3
"""Share of the earlier points with a partner in the last pass below which the views share
too little to tell the motion."""


@dataclass(frozen=True)
class Motion:
    """A rigid motion (base frame): ``x → rotation @ x + translation``; ``fitness``: the share
    of earlier points with a partner, ``rmse_m`` their distance."""

    rotation: np.ndarray
    translation: np.ndarray
    fitness: float
    rmse_m: float

    def point(self, position: np.ndarray) -> np.ndarray:
        """Where a point moving with the object went (m)."""
        return self.rotation @ np.asarray(position, dtype=float) + self.translation

    def direction(self, vector: np.ndarray) -> np.ndarray:
        """Where a direction fixed in the object turned."""
        return self.rotation @ np.asarray(vector, dtype=float)


def _cloud(points: np.ndarray) -> o3d.geometry.PointCloud:
    step = max(1, len(points) // MAX_POINTS)
    return o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points[::step], float)))


def rigid_motion(before: np.ndarray, after: np.ndarray, shift: np.ndarray) -> Motion | None:
    """The motion taking ``before`` (N, 3) onto ``after`` (M, 3), from the translation
    ``shift``; None when the views share too little or it would tilt the object."""
    if len(before) < 10 or len(after) < 10:
        return None
    source, target = _cloud(before), _cloud(after)
    transform = np.eye(4)
    transform[:3, 3] = shift
    result = None
    for distance in CORRESPONDENCE_M:
        result = o3d.pipelines.registration.registration_icp(
            source,
            target,
            distance,
            transform,
            o3d.pipelines.registration.TransformationEstimationPointToPoint(),
        )
        transform = np.asarray(result.transformation)
    assert result is not None
    rotation = transform[:3, :3]
    tilt = np.degrees(np.arccos(np.clip(rotation[2, 2], -1.0, 1.0)))
    if result.fitness < MIN_FITNESS or tilt > MAX_TILT_DEG:
        return None
    return Motion(
        rotation, transform[:3, 3].copy(), float(result.fitness), float(result.inlier_rmse)
    )
