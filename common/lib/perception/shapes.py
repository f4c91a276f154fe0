"""Small geometric fits on point sets (numpy only): rectangles, circles, spheres, directions.

Every function takes plain arrays in metres and knows nothing about observations, so each is
checked on synthetic shapes. Fits that can fail return ``None`` instead of raising: the caller
decides whether a failed fit is an error (and names the feature) or a reason to try another
model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_MIN_POINTS = 3


@dataclass(frozen=True)
class OrientedRect:
    """A rectangle in the horizontal plane (base frame xy, m).

    ``axes`` rows are the two unit edge directions (right-handed: ``axes[1]`` is ``axes[0]``
    turned +90° about z); ``half`` holds the half side lengths along them.
    """

    center: np.ndarray  # (2,)
    axes: np.ndarray  # (2, 2)
    half: np.ndarray  # (2,)

    def local(self, xy: np.ndarray) -> np.ndarray:
        """(N, 2) coordinates of base-frame xy points along the rectangle's axes."""
        return (np.asarray(xy, dtype=float) - self.center) @ self.axes.T

    def corners(self) -> np.ndarray:
        """(4, 2) corners, counter-clockwise."""
        signs = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float)
        return self.center + (signs * self.half) @ self.axes

    def side_midpoint(self, direction_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The midpoint of the side whose outward normal is closest to ``direction_xy``,
        and that outward normal (both base-frame xy)."""
        d = np.asarray(direction_xy, dtype=float)
        scores = self.axes @ d
        k = int(np.argmax(np.abs(scores)))
        normal = self.axes[k] * (1.0 if scores[k] >= 0 else -1.0)
        return self.center + normal * self.half[k], normal

    @property
    def area(self) -> float:
        return float(4.0 * self.half[0] * self.half[1])


_HULL_DIRECTIONS = 128
_HULL_CELL_M = 0.001
RANSAC_SCORED = 600
"""RANSAC hypotheses are scored on at most this many points."""


def _extreme_points(xy: np.ndarray) -> np.ndarray:
    """The points extreme along many directions: a superset of the hull's corners (up to the
    angular resolution and 1 mm), so that the exact hull below runs on a few hundred points.
    One point per square millimetre is kept first: the points of a vertical face all fall
    on one line seen from above."""
    if len(xy) <= _HULL_DIRECTIONS:
        return xy
    cells = np.floor(xy / _HULL_CELL_M).astype(np.int64)
    _, first = np.unique(cells[:, 0] * 2**32 + cells[:, 1], return_index=True)
    xy = xy[first]
    if len(xy) <= _HULL_DIRECTIONS:
        return xy
    angles = np.linspace(0.0, 2.0 * np.pi, _HULL_DIRECTIONS, endpoint=False)
    directions = np.column_stack([np.cos(angles), np.sin(angles)])
    return xy[np.unique(np.argmax(xy @ directions.T, axis=0))]


def _hull_2d(xy: np.ndarray) -> np.ndarray:
    """Convex hull (counter-clockwise) by the monotone chain; duplicates removed."""
    pts = _extreme_points(np.asarray(xy, dtype=float))
    pts = np.unique(np.round(pts, 6), axis=0)
    if len(pts) < _MIN_POINTS:
        return pts
    pts = pts[np.lexsort((pts[:, 1], pts[:, 0]))]

    def half(points: np.ndarray) -> list[np.ndarray]:
        chain: list[np.ndarray] = []
        for p in points:
            while len(chain) >= 2:
                a, b = chain[-2], chain[-1]
                if (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) > 0:
                    break
                chain.pop()
            chain.append(p)
        return chain

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def hull_area(xy: np.ndarray) -> float:
    """Area of the convex hull of 2D points (their units squared; 0 for fewer than three
    corners): the shoelace formula over :func:`_hull_2d`."""
    hull = _hull_2d(xy)
    if len(hull) < _MIN_POINTS:
        return 0.0
    x, y = hull[:, 0], hull[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def _hull_edges(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The convex hull of horizontal points and the unit directions of its edges, or None
    when the hull has fewer than three corners."""
    hull = _hull_2d(xy)
    if len(hull) < _MIN_POINTS:
        return None
    edges = np.roll(hull, -1, axis=0) - hull
    lengths = np.linalg.norm(edges, axis=1)
    keep = lengths > 1e-9
    return hull, edges[keep] / lengths[keep, None]


def min_area_rect(xy: np.ndarray) -> OrientedRect | None:
    """The minimum-area rectangle around horizontal points (N, 2), or None for < 3 points.

    Rotating calipers on the convex hull: one side of the optimum lies on a hull edge.
    """
    found = _hull_edges(xy)
    if found is None:
        return None
    hull, edges = found
    best: tuple[float, np.ndarray, np.ndarray, np.ndarray] | None = None
    for e in edges:
        axes = np.array([e, [-e[1], e[0]]])
        local = hull @ axes.T
        lo, hi = local.min(axis=0), local.max(axis=0)
        area = float(np.prod(hi - lo))
        if best is None or area < best[0] - 1e-12:
            best = (area, axes, lo, hi)
    assert best is not None
    _, axes, lo, hi = best
    center = ((lo + hi) / 2.0) @ axes
    return OrientedRect(center=center, axes=axes, half=(hi - lo) / 2.0)


@dataclass(frozen=True)
class Calipers:
    """Widths of a horizontal point set (m): the narrowest, the direction across it (rad
    about world z from world x, in [0, π)) and the widest (its diameter)."""

    width_m: float
    width_yaw: float
    length_m: float

    @property
    def roundness(self) -> float:
        """Narrowest over widest width: 1 for a circle, 0.71 for a square, 0 for a line."""
        return self.width_m / max(self.length_m, 1e-9)


def calipers(xy: np.ndarray) -> Calipers | None:
    """The :class:`Calipers` of horizontal points (N, 2), or None for < 3 points.

    On the convex hull: the narrowest width lies across one of its edges (the largest
    distance of a hull point from that edge's line), the widest is its diameter.
    """
    found = _hull_edges(xy)
    if found is None:
        return None
    hull, edges = found
    normals = np.column_stack([-edges[:, 1], edges[:, 0]])
    spans = np.ptp(hull @ normals.T, axis=0)
    k = int(np.argmin(spans))
    diameter = float(np.linalg.norm(hull[:, None, :] - hull[None, :, :], axis=-1).max())
    yaw = float(np.arctan2(normals[k, 1], normals[k, 0]) % np.pi)
    return Calipers(width_m=float(spans[k]), width_yaw=yaw, length_m=diameter)


def _nsphere_lstsq(points: np.ndarray) -> tuple[np.ndarray, float] | None:
    """Algebraic least-squares circle (2-D points) or sphere (3-D): centre and radius."""
    dims = points.shape[1]
    a = np.column_stack([2 * points, np.ones(len(points))])
    b = (points**2).sum(axis=1)
    solution, *_ = np.linalg.lstsq(a, b, rcond=None)
    center = solution[:dims]
    r2 = solution[dims] + center @ center
    if not np.isfinite(r2) or r2 <= 0:
        return None
    return center, float(np.sqrt(r2))


def fit_circle(xy: np.ndarray) -> tuple[np.ndarray, float] | None:
    """Least-squares circle (centre (2,), radius) through horizontal points, or None."""
    pts = np.asarray(xy, dtype=float)
    return _nsphere_lstsq(pts) if len(pts) >= _MIN_POINTS else None


@dataclass(frozen=True)
class SphereFit:
    """A sphere fitted to part of a cloud: centre (m), radius (m), inlier mask and RMS (m)."""

    center: np.ndarray
    radius: float
    inliers: np.ndarray
    rms: float

    @property
    def inlier_fraction(self) -> float:
        return float(self.inliers.mean()) if len(self.inliers) else 0.0


def fit_sphere(
    points: np.ndarray,
    *,
    tolerance_m: float = 0.002,
    max_radius_m: float = 1.0,
    iterations: int = 200,
    seed: int = 0,
) -> SphereFit | None:
    """RANSAC sphere over (N, 3) points, refined by least squares on its inliers.

    Deterministic for a given ``seed``. Spheres larger than ``max_radius_m`` are refused
    (a nearly flat patch fits any huge sphere). None when no sphere has ≥ 4 inliers.
    """
    pts = np.asarray(points, dtype=float)
    if len(pts) < 4:
        return None
    rng = np.random.default_rng(seed)
    # hypotheses are scored on a subsample; the winner is refined on every point
    scored = pts if len(pts) <= RANSAC_SCORED else pts[rng.choice(len(pts), RANSAC_SCORED, False)]
    # samples with a repeated point are singular and dropped below
    samples = scored[rng.integers(0, len(scored), (iterations, 4))]
    # the sphere through 4 points: |p|² = 2 c·p + (r² − |c|²), a 4×4 linear system each
    a = np.concatenate([2 * samples, np.ones((iterations, 4, 1))], axis=2)
    b = (samples**2).sum(axis=2)
    solvable = np.abs(np.linalg.det(a)) > 1e-18
    if not solvable.any():
        return None
    solution = np.linalg.solve(a[solvable], b[solvable][..., None])[..., 0]
    centres = solution[:, :3]
    r2 = solution[:, 3] + (centres**2).sum(axis=1)
    valid = (r2 > 0) & (r2 <= max_radius_m**2)
    if not valid.any():
        return None
    centres, radii = centres[valid], np.sqrt(r2[valid])
    residual = np.abs(np.linalg.norm(scored[None] - centres[:, None], axis=2) - radii[:, None])
    k = int(np.argmax((residual < tolerance_m).sum(axis=1)))
    best: tuple[np.ndarray, float] = (centres[k], float(radii[k]))
    for _ in range(3):  # refine on the inliers of the current model
        inliers = np.abs(np.linalg.norm(pts - best[0], axis=1) - best[1]) < tolerance_m
        if inliers.sum() < 4:
            return None
        refined = _nsphere_lstsq(pts[inliers])
        if refined is None or refined[1] > max_radius_m:
            break
        best = refined
    residual = np.linalg.norm(pts - best[0], axis=1) - best[1]
    inliers = np.abs(residual) < tolerance_m
    rms = float(np.sqrt(np.mean(residual[inliers] ** 2))) if inliers.any() else float("inf")
    return SphereFit(center=best[0], radius=best[1], inliers=inliers, rms=rms)


def fit_resting_sphere(
    points: np.ndarray, fit: SphereFit, support_z: float, iterations: int = 10
) -> SphereFit:
    """Refit ``fit`` as a sphere resting on the horizontal surface at ``support_z`` (m):
    centre height = ``support_z`` + radius, so only the centre's xy and the radius are free.

    A single view sees one cap of a sphere, along which centre and radius trade off against
    each other under depth noise; the contact with the surface fixes that. Gauss–Newton on
    the geometric residuals of ``fit``'s inliers, started from ``fit``; ``fit`` is returned
    unchanged when the refit does not converge to a positive radius.
    """
    pts = np.asarray(points, dtype=float)[fit.inliers]
    x = np.array([fit.center[0], fit.center[1], max(fit.center[2] - support_z, 1e-3)])
    for _ in range(iterations):
        offset = pts - np.array([x[0], x[1], support_z + x[2]])
        distance = np.linalg.norm(offset, axis=1)
        if np.any(distance <= 0):
            return fit
        unit = offset / distance[:, None]
        jacobian = np.column_stack([-unit[:, 0], -unit[:, 1], -unit[:, 2] - 1.0])
        step, *_ = np.linalg.lstsq(jacobian, x[2] - distance, rcond=None)
        x = x + step
        if np.linalg.norm(step) < 1e-7:
            break
    if not np.isfinite(x).all() or x[2] <= 0:
        return fit
    center = np.array([x[0], x[1], support_z + x[2]])
    residual = np.linalg.norm(np.asarray(points, dtype=float) - center, axis=1) - x[2]
    rms = float(np.sqrt(np.mean(residual[fit.inliers] ** 2)))
    return SphereFit(center=center, radius=float(x[2]), inliers=fit.inliers, rms=rms)


def principal_direction(points: np.ndarray) -> tuple[np.ndarray, float] | None:
    """The unit direction of largest spread of (N, 3) points and how dominant it is.

    The second value is ``1 − λ₂/λ₁`` (0: no preferred direction, 1: points on a line).
    None for fewer than 2 distinct points.
    """
    pts = np.asarray(points, dtype=float)
    if len(pts) < 2:
        return None
    centred = pts - pts.mean(axis=0)
    covariance = centred.T @ centred / len(pts)
    values, vectors = np.linalg.eigh(covariance)
    if values[-1] <= 1e-12:
        return None
    return vectors[:, -1], float(1.0 - values[-2] / values[-1])


def angle_between(a: np.ndarray, b: np.ndarray) -> float:
    """Angle (rad) between two non-zero vectors."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    c = float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


@dataclass(frozen=True)
class EllipsoidFit:
    """An ellipsoid with one vertical axis (any yaw), fitted by least squares."""

    center: np.ndarray  # (3,)
    semi_axes: np.ndarray  # (3,) two horizontal (largest first), then the vertical one
    rms: float  # RMS of the approximate geometric distance of the points to it (m)


def fit_upright_ellipsoid(points: np.ndarray) -> EllipsoidFit | None:
    """Least-squares ellipsoid ``Ax² + By² + Cxy + Dz² + Ex + Fy + Gz + H = 0`` (a lying
    fruit, a melon: principal axes horizontal except one vertical) through (N, 3) points.

    Returns None when the best quadric is not an ellipsoid. Distances are the algebraic
    residual over the gradient norm (first-order geometric distance).
    """
    pts = np.asarray(points, dtype=float)
    if len(pts) < 12:
        return None
    mean = pts.mean(axis=0)
    scale = float(np.abs(pts - mean).max()) or 1.0
    x, y, z = ((pts - mean) / scale).T
    design = np.column_stack([x * x, y * y, x * y, z * z, x, y, z, np.ones_like(x)])
    _, _, vt = np.linalg.svd(design, full_matrices=False)
    a, b, c, d, e, f, g, h = vt[-1]
    if a < 0:
        a, b, c, d, e, f, g, h = -a, -b, -c, -d, -e, -f, -g, -h
    if not (b > 0 and d > 0 and 4 * a * b - c * c > 0):
        return None
    quad = np.array([[2 * a, c, 0.0], [c, 2 * b, 0.0], [0.0, 0.0, 2 * d]])
    centre = np.linalg.solve(quad, -np.array([e, f, g]))
    k = -(h + 0.5 * np.array([e, f, g]) @ centre)
    if k <= 0:
        return None
    horizontal = np.linalg.eigvalsh(np.array([[a, c / 2], [c / 2, b]]))
    semi = np.sqrt(k / np.array([horizontal[0], horizontal[1], d])) * scale
    value = design @ np.array([a, b, c, d, e, f, g, h])
    gradient = np.column_stack([2 * a * x + c * y + e, 2 * b * y + c * x + f, 2 * d * z + g])
    distance = np.abs(value) / np.maximum(np.linalg.norm(gradient, axis=1), 1e-12) * scale
    return EllipsoidFit(
        center=centre * scale + mean,
        semi_axes=semi,
        rms=float(np.sqrt(np.mean(distance**2))),
    )
