"""Planes and surface normals with open3d, estimated only where they are asked for.

open3d's normal estimation costs ~1.4 µs per point here (LIBRARY-NOTES: 380 ms for a whole
640×480 cloud), so :func:`local_normal` runs it on the neighbourhood of one point only.
Normals are oriented toward the camera: a surface the camera sees faces it, so "toward the
camera" is "out of the surface".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d

NORMAL_RADIUS_M = 0.01
"""Neighbourhood radius of open3d's per-point normal estimation."""
NORMAL_MAX_NN = 30
AGREEMENT_DEG = 20.0
"""Per-point normals within this angle of each other count as the same surface."""
MODE_CANDIDATES = 200
SLAB_M = 0.002
"""Agreeing points within ±1.5 slabs of the heaviest offset are one plane (a handle's face
parallel to the panel behind it is another)."""
MIN_NEIGHBOURS = 50
"""The neighbourhood of a normal widens (2×, 4×) until it holds this many points."""


@dataclass(frozen=True)
class NormalEstimate:
    """A surface normal and the evidence behind it."""

    normal: np.ndarray  # (3,) unit, toward the camera
    n_points: int  # points in the neighbourhood
    n_agreeing: int  # of which have a normal within AGREEMENT_DEG of the result
    spread_deg: float  # mean angle of the agreeing normals to the result


def _cloud(points: np.ndarray) -> o3d.geometry.PointCloud:
    return o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points, dtype=float)))


def point_normals(points: np.ndarray, camera: np.ndarray) -> np.ndarray:
    """(N, 3) open3d normals of every point (hybrid radius/k-NN search), facing the camera."""
    cloud = _cloud(points)
    cloud.estimate_normals(
        o3d.geometry.KDTreeSearchParamHybrid(radius=NORMAL_RADIUS_M, max_nn=NORMAL_MAX_NN)
    )
    cloud.orient_normals_towards_camera_location(np.asarray(camera, dtype=float))
    return np.asarray(cloud.normals).copy()


def dominant_direction(
    vectors: np.ndarray, weights: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray] | None:
    """The direction most of the unit ``vectors`` agree on, and the mask of those that do.

    Mode seeking, so that a minority on another face (an edge, a handle, the top of a
    protrusion) does not tilt the result: the candidate (one of the vectors) with the most
    weight within :data:`AGREEMENT_DEG` of it wins, then the agreeing vectors are averaged
    (twice, re-selecting). None when no vector is finite or they cancel out.
    """
    v = np.asarray(vectors, dtype=float)
    w = np.ones(len(v)) if weights is None else np.asarray(weights, dtype=float)
    finite = np.isfinite(v).all(axis=1)
    if not finite.any():
        return None
    v, w = v[finite], w[finite]
    cos_limit = np.cos(np.radians(AGREEMENT_DEG))
    step = max(1, len(v) // MODE_CANDIDATES)
    candidates = v[::step]
    support = ((candidates @ v.T) >= cos_limit) @ w
    direction = candidates[int(np.argmax(support))]
    agreeing = np.zeros(len(v), dtype=bool)
    for _ in range(2):
        agreeing = v @ direction >= cos_limit
        mean = (v[agreeing] * w[agreeing, None]).sum(axis=0)
        norm = float(np.linalg.norm(mean))
        if norm < 1e-9:
            return None
        direction = mean / norm
    keep = np.zeros(len(finite), dtype=bool)
    keep[np.flatnonzero(finite)[agreeing]] = True
    return direction, keep


def local_normal(
    points: np.ndarray, at: np.ndarray, camera: np.ndarray, *, radius_m: float = 0.02
) -> NormalEstimate | None:
    """The surface normal near ``at`` from the (N, 3) ``points`` of one surface or object.

    Takes the points within ``radius_m`` of ``at`` (widening up to 4× until at least
    :data:`MIN_NEIGHBOURS` are found), estimates per-point normals with open3d, finds the
    direction most of them agree on (weighted toward the points nearest ``at``), and returns
    the normal of the plane through the agreeing points of the most populated slab along it.
    None when too few points are near.
    """
    pts = np.asarray(points, dtype=float)
    distance = np.linalg.norm(pts - np.asarray(at, dtype=float), axis=1)
    near = np.zeros(len(pts), dtype=bool)
    for scale in (1.0, 2.0, 4.0):
        near = distance <= radius_m * scale
        if near.sum() >= MIN_NEIGHBOURS:
            break
    if near.sum() < 3:
        return None
    normals = point_normals(pts[near], camera)
    closeness = 1.0 / (1.0 + (distance[near] / radius_m) ** 2)
    found = _surface_through(pts[near], normals, closeness, np.asarray(at, dtype=float))
    if found is None:
        found = dominant_direction(normals, closeness)
    if found is None:
        return None
    direction, agreeing = found
    surface = pts[near][agreeing]
    offsets = surface @ direction
    bins = np.round(offsets / SLAB_M).astype(int)
    values, inverse = np.unique(bins, return_inverse=True)
    heaviest = values[int(np.argmax(np.bincount(inverse, weights=closeness[agreeing])))]
    direction = _plane_normal(surface[np.abs(bins - heaviest) <= 1], direction)
    angles = np.degrees(np.arccos(np.clip(normals[agreeing] @ direction, -1.0, 1.0)))
    return NormalEstimate(
        normal=direction,
        n_points=int(near.sum()),
        n_agreeing=int(agreeing.sum()),
        spread_deg=float(angles.mean()) if len(angles) else 0.0,
    )


FLAT_SHARE = 0.85
"""A neighbourhood is one flat patch when this share of its points lie on one plane within
the depth noise measured around it (a mark on a board, the middle of a panel)."""
FLAT_CUT = 2.5
"""Inliers lie within this many robust standard deviations (1.4826 · MAD) of the plane."""
FLAT_SPAN = 4.0
"""The patch must extend this many noise deviations across its narrower direction, or the
plane could turn about the patch's long axis (a thin stroke seen alone)."""
FLAT_MIN_POINTS = 30
SEED_TOLERANCE_M = 0.004
"""The RANSAC plane that seeds the re-weighting counts points within this of it (about the
depth noise at a metre); the re-weighting then measures the noise itself."""


def flat_normal(points: np.ndarray, at: np.ndarray, camera: np.ndarray) -> NormalEstimate | None:
    """The normal of the one plane that nearly all ``points`` lie on and that passes through
    ``at`` (within :data:`THROUGH_M`), or None (see :func:`flat_patch`)."""
    plane = flat_patch(points, camera)
    if plane is None or abs(plane.normal @ np.asarray(at, dtype=float) - plane.offset) > THROUGH_M:
        return None
    return NormalEstimate(
        normal=plane.normal,
        n_points=len(points),
        n_agreeing=len(plane.inliers),
        spread_deg=0.0,
    )


def flat_patch(points: np.ndarray, camera: np.ndarray) -> Plane | None:
    """The plane of ``points`` when nearly all of them lie on it, else None.

    Iteratively re-weighted least squares: a total-least-squares plane through the current
    inliers, the noise scale from the median absolute residual, the inliers re-selected
    within :data:`FLAT_CUT` scales (flying pixels and other surfaces drop out). Per-point
    normals over 1 cm are blurred by depth noise of a few millimetres at a metre, and a
    surface seen at a grazing angle is sampled unevenly; the plane through all its points
    is not. None when fewer than :data:`FLAT_SHARE` of the points are inliers (two surfaces
    meet here) or the inliers do not span a plane.
    """
    pts = np.asarray(points, dtype=float)
    finite = np.isfinite(pts).all(axis=1)
    pts = pts[finite]
    if len(pts) < FLAT_MIN_POINTS:
        return None
    seed = fit_plane(pts, pts.mean(axis=0) + 1.0, tolerance_m=SEED_TOLERANCE_M)
    if seed is None:
        return None
    inliers = np.zeros(len(pts), dtype=bool)
    inliers[seed.inliers] = True
    normal = seed.normal
    centre = pts.mean(axis=0)
    scale = 0.0
    for _ in range(8):
        centre = pts[inliers].mean(axis=0)
        centred = pts[inliers] - centre
        values, vectors = np.linalg.eigh(centred.T @ centred)
        normal = vectors[:, 0]
        residual = np.abs((pts - centre) @ normal)
        scale = max(1.4826 * float(np.median(residual[inliers])), 1e-4)
        updated = residual <= FLAT_CUT * scale
        if updated.sum() < 3:
            return None
        if np.array_equal(updated, inliers):
            break
        inliers = updated
    if inliers.sum() < FLAT_SHARE * len(pts):
        return None
    centred = pts[inliers] - centre
    values = np.linalg.eigvalsh(centred.T @ centred / len(centred))
    if np.sqrt(max(values[1], 0.0)) < FLAT_SPAN * scale:
        return None
    if normal @ (np.asarray(camera, dtype=float) - centre) < 0:
        normal = -normal
    kept = np.flatnonzero(finite)[inliers]
    return Plane(normal=normal, offset=float(normal @ centre), inliers=kept)


THROUGH_M = 0.006
"""A surface passes through the asked point when the point lies within this of its plane
(depth noise and the keypoint's own error): the top edge of a panel near a point on the
panel's face is another surface, however many of its normals agree."""
MIN_THROUGH = 10


def _surface_through(
    points: np.ndarray, normals: np.ndarray, weights: np.ndarray, at: np.ndarray
) -> tuple[np.ndarray, np.ndarray] | None:
    """:func:`dominant_direction` of the per-point normals whose plane passes through ``at``:
    each point votes for its normal only if ``at`` lies on the plane through it (within
    :data:`THROUGH_M`); None when fewer than :data:`MIN_THROUGH` points do."""
    finite = np.isfinite(normals).all(axis=1)
    on_plane = np.zeros(len(points), dtype=bool)
    on_plane[finite] = np.abs(np.sum((points[finite] - at) * normals[finite], axis=1)) <= THROUGH_M
    if on_plane.sum() < MIN_THROUGH:
        return None
    found = dominant_direction(normals[on_plane], weights[on_plane])
    if found is None:
        return None
    direction, _ = found
    cos_limit = np.cos(np.radians(AGREEMENT_DEG))
    agreeing = finite.copy()
    agreeing[finite] = normals[finite] @ direction >= cos_limit
    agreeing &= np.abs((points - at) @ direction) <= THROUGH_M
    if agreeing.sum() < 3:
        return None
    return direction, agreeing


def least_squares_plane(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(centroid, unit normal of either sign) of the least-squares plane of (N, 3) points:
    the direction of their covariance's least eigenvalue."""
    centre = points.mean(axis=0)
    centred = points - centre
    _, vectors = np.linalg.eigh(centred.T @ centred)
    return centre, vectors[:, 0]


def _plane_normal(points: np.ndarray, guess: np.ndarray) -> np.ndarray:
    """The normal of the plane through the points of one surface (their covariance's least
    direction), which per-point normals blurred near edges do not tilt; ``guess`` when the
    points are too few or the plane disagrees with it by more than AGREEMENT_DEG."""
    if len(points) < 3:
        return guess
    normal = least_squares_plane(points)[1]
    if normal @ guess < 0:
        normal = -normal
    if normal @ guess < np.cos(np.radians(AGREEMENT_DEG)):
        return guess
    return normal


@dataclass(frozen=True)
class Plane:
    """A plane ``normal · p = offset`` (unit normal toward the camera) and its inliers."""

    normal: np.ndarray
    offset: float
    inliers: np.ndarray  # indices into the fitted points


def fit_plane(
    points: np.ndarray, camera: np.ndarray, *, tolerance_m: float = 0.003, iterations: int = 200
) -> Plane | None:
    """The dominant plane of (N, 3) points (open3d RANSAC), its normal facing the camera.

    Seeds open3d's random generator first, so the same points give the same plane.
    """
    pts = np.asarray(points, dtype=float)
    if len(pts) < 3:
        return None
    o3d.utility.random.seed(0)
    model, inliers = _cloud(pts).segment_plane(
        distance_threshold=tolerance_m, ransac_n=3, num_iterations=iterations
    )
    normal = np.asarray(model[:3], dtype=float)
    norm = float(np.linalg.norm(normal))
    if norm < 1e-12 or len(inliers) < 3:
        return None
    normal, offset = normal / norm, -float(model[3]) / norm
    if normal @ (np.asarray(camera, dtype=float) - pts[inliers].mean(axis=0)) < 0:
        normal, offset = -normal, -offset
    return Plane(normal=normal, offset=offset, inliers=np.asarray(inliers, dtype=int))
