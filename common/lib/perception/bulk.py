"""The centre of an object's bulk when its visible points are one sphere or one upright
ellipsoid (base frame, m).

Shared by the Vision Module, which grounds ``<object>_body_center`` there, and by the agents,
which plan heights relative to that keypoint: both must agree on where it lies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from common.lib.perception.extents import depth_noise_m, object_extents
from common.lib.perception.pointcloud import SceneCloud
from common.lib.perception.shapes import fit_resting_sphere, fit_sphere, fit_upright_ellipsoid

SPHERE_TOLERANCE_M = 0.002
SPHERE_NOISE_TOLERANCE = 3.0
SPHERE_MIN_INLIERS = 0.5
SPHERE_MAX_RMS_FRACTION = 0.35
"""A body is taken for a sphere when ≥ half its visible points lie within a tolerance of one
*and* those points scatter less than 0.35 of it RMS about it: points of a box or an ellipsoid
that the tolerance lets in spread evenly over the band (RMS ≈ 0.58 of it), a sphere's only by
the depth noise. The tolerance is 2 mm, or 3σ of the depth noise measured around the object
(:func:`~common.lib.perception.extents.depth_noise_m`) where that is larger."""
SUPPORT_SLACK_M = 0.003
"""How far below the surface an object stands on a fitted sphere's bottom may reach (m)."""


@dataclass(frozen=True)
class BulkFit:
    """A fitted bulk: its centre (m, base frame), its narrowest horizontal width (m: a
    sphere's diameter, an ellipsoid's smaller horizontal axis), how many points decided it,
    and how. The fit sees the far side a single view hides, so the width is the object's,
    not the visible part's (wider under a dilated mask, narrower under an eroded one)."""

    center: np.ndarray
    width_m: float
    n_points: int
    note: str


def fitted_bulk(scene: SceneCloud, label: str) -> BulkFit | None:
    """The centre of the sphere (refitted touching the surface below when it rests on it) or
    the upright ellipsoid that the visible points of ``label`` form; None when they form
    neither (a box, a can: the caller measures those from their extents)."""
    return scene.memoised(("fitted_bulk", label), lambda: _fit(scene, label))


def _fit(scene: SceneCloud, label: str) -> BulkFit | None:
    extents = object_extents(scene, label)
    points = scene.object(label).points
    largest = float(2.0 * extents.footprint.half.max())
    tolerance = max(SPHERE_TOLERANCE_M, SPHERE_NOISE_TOLERANCE * depth_noise_m(scene, label))
    max_rms = SPHERE_MAX_RMS_FRACTION * tolerance
    sphere = fit_sphere(points, tolerance_m=tolerance, max_radius_m=0.75 * largest + 1e-3)
    if (
        sphere is not None
        and sphere.inlier_fraction >= SPHERE_MIN_INLIERS
        and sphere.rms <= max_rms
        # a solid sphere does not reach through what it stands on (a flat patch fits a
        # large sphere whose bottom lies under the table)
        and sphere.center[2] - sphere.radius >= extents.support_z - tolerance - SUPPORT_SLACK_M
    ):
        resting = sphere.center[2] - sphere.radius <= extents.support_z + tolerance
        if resting:
            sphere = fit_resting_sphere(points, sphere, extents.support_z)
        return BulkFit(
            sphere.center,
            2.0 * sphere.radius,
            int(sphere.inliers.sum()),
            f"sphere fit{' resting on the surface below' if resting else ''}: "
            f"r = {sphere.radius * 100:.1f} cm, {sphere.inlier_fraction:.0%} of "
            f"points within {tolerance * 1e3:.1f} mm (RMS {sphere.rms * 1e3:.2f} mm)",
        )
    ellipsoid = fit_upright_ellipsoid(points)
    if ellipsoid is not None and ellipsoid.rms <= max_rms and ellipsoid.semi_axes.max() <= largest:
        a, b, c = ellipsoid.semi_axes * 100
        return BulkFit(
            ellipsoid.center,
            2.0 * float(ellipsoid.semi_axes[1]),
            len(points),
            f"ellipsoid fit: {a:.1f} × {b:.1f} × {c:.1f} cm, RMS {ellipsoid.rms * 1e3:.2f} mm",
        )
    return None
