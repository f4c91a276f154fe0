"""Read the capital letter printed on a cube from one RGB-D view.

The block's faces are found from depth alone: the masked pixels are back-projected to the
robot base frame (m), the top face is the band of points just below the highest robust
height, and its in-plane axes and half size come from the minimum-area rectangle of that
band seen from above. Two faces are then sampled on a regular grid in 3D and projected
into the image (bilinear RGB): the top face and the side face that looks most toward the
camera. Each grid is compared with templates of A–Z rendered once in DejaVu Sans Bold (the
face font), at the four in-plane rotations by 90° (the face's axes are ambiguous; mirror
images never occur because the grid is built right-handed about the outward normal), by
zero-mean normalised cross-correlation over a few shifts and scales. A letter's score is
the mean of its best correlation on each face read.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import cast

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from common.contracts.base import Pose
from common.contracts.errors import GroundingError
from common.contracts.observation import CameraIntrinsics, Observation
from common.lib.perception.masks import dilate
from common.lib.perception.pointcloud import camera_rays, project
from common.lib.perception.shapes import min_area_rect

LETTERS = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"
GRID = 24
"""Samples per face side: a 45 mm face spans about 20 px at the working distance."""

TEMPLATE_PX = 96
"""Templates are rendered at this size and area-averaged down to ``GRID``."""

SURE_CONFIDENCE = 0.6
"""A read is sure only above this correlation. Over fix_typo seeds 0–19, correct reads scored
0.87–0.95 (ideal) and 0.71–0.94 (realistic); masks holding two merged blocks, a blank face
and a wrong face scored below 0.35."""

SURE_MARGIN = 0.01
"""…and only when the runner-up letter scores this much lower: a guard against ties. Margins
are small by nature for O (its template correlates 0.96 with Q's); correct reads over seeds
0–19 had margins of 0.011–0.34."""

MIN_TOP_POINTS = 30
"""Fewer valid depth points on the top face than this cannot fix its rectangle."""

TOP_BAND_M = 0.006
"""Points within this of the top height belong to the top face (depth noise ≈ 3 mm at 1 m)."""

COMPACT_SPREAD = 2.0
"""A square's points lie within 1.77 times their median distance from its centre (its corners
at √2 half sizes, the median at 0.8): twice the median keeps the whole face."""

RING_PX = (4, 8)
"""The surface under a block is read in this ring of pixels around its mask (masks may be
dilated by up to 3 px, so the ring starts outside the block)."""

HALF_RATIO_RANGE = (0.8, 1.8)
"""The height-based half size is trusted within this ratio of the top face's seen half size
(an eroded mask shows a top face down to ~0.6 of its side)."""

MIN_CONTRAST = 0.04
"""Grey standard deviation (0–1 scale) below which a face is blank: its correlation is 0."""

OCCLUSION_M = 0.01
"""A sample whose depth reading is this much nearer than the sample is hidden."""

ROTATIONS = (0, 1, 2, 3)

SHIFTS = (-0.12, 0.0, 0.12)
"""Grid shifts as fractions of the face half size (the rectangle is a few mm off)."""

SCALES = (0.9, 1.0, 1.1)
"""Grid scales about the face centre (erosion/dilation of the mask changes the extent)."""


@dataclass(frozen=True)
class GlyphRead:
    """The letter read from a block, with its normalised correlation and lead."""

    letter: str  # "A".."Z"
    confidence: float  # normalised correlation of the best template, in [-1, 1]
    margin: float  # best score minus the best score of any other letter

    @property
    def sure(self) -> bool:
        """Confident and unambiguous (see :data:`SURE_CONFIDENCE`, :data:`SURE_MARGIN`)."""
        return self.confidence >= SURE_CONFIDENCE and self.margin >= SURE_MARGIN


@dataclass(frozen=True)
class Face:
    """A square face in the base frame (m): centre, in-plane unit ``right``/``up`` with
    ``right × up`` the outward normal (so a letter is never seen mirrored), half size."""

    center: np.ndarray  # (3,)
    right: np.ndarray  # (3,)
    up: np.ndarray  # (3,)
    half: float


@dataclass(frozen=True)
class _View:
    """The camera part of an observation: what ``project`` reads."""

    intrinsics: CameraIntrinsics
    camera_pose: Pose | None


def render_glyph(letter: str, px: int = TEMPLATE_PX) -> np.ndarray:
    """(px, px) grey image in [0, 1] of ``letter`` centred on a white square face, row 0 at
    the top of the letter: DejaVu Sans Bold at 0.8 of the face height, as the blocks print."""
    fig = Figure(figsize=(1, 1), dpi=px)
    canvas = FigureCanvasAgg(fig)
    fig.patch.set_facecolor((1.0, 1.0, 1.0))
    fig.text(
        0.5,
        0.5,
        letter,
        ha="center",
        va="center",
        fontsize=0.8 * 72,
        weight="bold",
        family="DejaVu Sans",
        color=(0.0, 0.0, 0.0),
    )
    canvas.draw()
    rgb = np.asarray(canvas.buffer_rgba())[..., :3].astype(np.float64) / 255.0
    return rgb.mean(axis=-1)


def _shrink(image: np.ndarray, size: int) -> np.ndarray:
    """Area-average a square image down to (size, size) (the camera integrates each pixel)."""
    n = image.shape[0]
    edges = np.linspace(0, n, size + 1).round().astype(int)
    rows = np.add.reduceat(image, edges[:-1], axis=0) / np.diff(edges)[:, None]
    return np.add.reduceat(rows, edges[:-1], axis=1) / np.diff(edges)[None, :]


def _normalise(vectors: np.ndarray) -> np.ndarray:
    """Rows made zero-mean and unit-norm; rows without contrast become 0."""
    centred = vectors - vectors.mean(axis=-1, keepdims=True)
    norm = np.linalg.norm(centred, axis=-1, keepdims=True)
    return np.where(norm > 1e-9, centred / np.maximum(norm, 1e-12), 0.0)


@lru_cache(maxsize=4)
def templates(size: int = GRID) -> np.ndarray:
    """(26, 4, size²) normalised templates: letter × rotation by k·90° counter-clockwise."""
    out = np.empty((len(LETTERS), 4, size * size))
    for i, letter in enumerate(LETTERS):
        small = _shrink(render_glyph(letter), size)
        for k in range(4):
            out[i, k] = np.rot90(small, k).ravel()
    return _normalise(out)


def _face_points(
    depth_m: np.ndarray, mask: np.ndarray, intrinsics: CameraIntrinsics, camera_pose: Pose
) -> np.ndarray:
    """(N, 3) base-frame points of the masked pixels with a depth return."""
    valid = np.asarray(mask, dtype=bool) & (depth_m > 0) & np.isfinite(depth_m)
    vv, uu = np.nonzero(valid)
    rays = camera_rays(intrinsics)[vv, uu] * depth_m[vv, uu, None].astype(np.float64)
    transform = camera_pose.matrix()
    return rays @ transform[:3, :3].T + transform[:3, 3]


def block_faces(
    depth_m: np.ndarray, mask: np.ndarray, intrinsics: CameraIntrinsics, camera_pose: Pose
) -> tuple[Face, Face]:
    """The top face and the side face most toward the camera of the cube under ``mask``.

    The top height is the 95th percentile of the points' z, refined to the median of the band
    below it; the rectangle's edges come from the minimum-area rectangle of the band, its
    extent from the 2nd–98th percentiles along them, and its half size from the block's height
    above its support (see :func:`_half_size`; eroded masks shrink the seen extent).
    The top face's ``up`` is the edge direction pointing most away from the camera (how the
    scene prints it, though the reader tries all four rotations). Raises
    :class:`GroundingError` when too few valid depth points lie on the top face.
    """
    points = _face_points(depth_m, mask, intrinsics, camera_pose)
    if len(points) < MIN_TOP_POINTS:
        raise GroundingError(
            f"letter block: {len(points)} masked pixels have valid depth, need at least "
            f"{MIN_TOP_POINTS} to find its top face",
            hint="the block is hidden, off-image or its depth is missing; move the camera",
        )
    top_z = float(np.percentile(points[:, 2], 95))
    top_z = float(np.median(points[points[:, 2] > top_z - TOP_BAND_M, 2]))
    top = _compact(points[np.abs(points[:, 2] - top_z) < TOP_BAND_M])
    rect = min_area_rect(top[:, :2]) if len(top) >= MIN_TOP_POINTS else None
    if rect is None:
        raise GroundingError(
            f"letter block: only {len(top)} valid depth points on its top face (need "
            f"{MIN_TOP_POINTS}) to rectify the face",
            hint="the top face is not seen; the block may be tipped over or occluded",
        )
    local = rect.local(top[:, :2])
    lo, hi = np.percentile(local, 2, axis=0), np.percentile(local, 98, axis=0)
    camera = np.asarray(camera_pose.position, dtype=float)
    toward = camera[:2] - rect.center
    toward /= max(float(np.linalg.norm(toward)), 1e-9)
    scores = rect.axes @ toward
    k = int(np.argmax(np.abs(scores)))
    sign = float(np.sign(scores[k]))
    front = rect.axes[k] * sign  # horizontal outward normal of the front face
    seen_half = float(np.mean(hi - lo) / 2)
    half = _half_size(depth_m, mask, intrinsics, camera_pose, top_z=top_z, seen_half=seen_half)
    # Detector masks are eroded or dilated by a few pixels all round, except where the top
    # face meets the front face inside the mask: that edge fixes the centre along ``front``.
    centre_local = (lo + hi) / 2
    centre_local[k] = (hi[k] - half) if sign > 0 else (lo[k] + half)
    centre_xy = rect.center + centre_local @ rect.axes
    z_axis = np.array([0.0, 0.0, 1.0])
    top_up = np.array([-front[0], -front[1], 0.0])
    top_face = Face(np.array([*centre_xy, top_z]), np.cross(top_up, z_axis), top_up, half)
    normal = np.array([front[0], front[1], 0.0])
    side_centre = np.array([*(centre_xy + front * half), top_z - half])
    side_face = Face(side_centre, np.cross(z_axis, normal), z_axis, half)
    return top_face, side_face


def _compact(points: np.ndarray) -> np.ndarray:
    """The top-face points within :data:`COMPACT_SPREAD` times their median horizontal
    distance from their median: a mask dilated over a neighbouring block takes a sliver of
    its top, at the same height, that would turn and shift the face's rectangle."""
    if len(points) == 0:
        return points
    distance = np.linalg.norm(points[:, :2] - np.median(points[:, :2], axis=0), axis=1)
    return points[distance <= COMPACT_SPREAD * np.median(distance)]


def _half_size(
    depth_m: np.ndarray,
    mask: np.ndarray,
    intrinsics: CameraIntrinsics,
    camera_pose: Pose,
    *,
    top_z: float,
    seen_half: float,
) -> float:
    """Half the cube's side (m): half its height above the surface it stands on.

    The surface height is the median of the points in a ring of pixels around the mask that lie
    clearly below the top; height is immune to the mask's erosion, the top face's visible
    extent is not. Falls back to ``seen_half`` (the top face's extent) when the ring sees no
    surface or the two disagree by more than :data:`HALF_RATIO_RANGE`.
    """
    ring = dilate(mask, RING_PX[1]) & ~dilate(mask, RING_PX[0])
    around = _face_points(depth_m, ring, intrinsics, camera_pose)[:, 2]
    below = around[around < top_z - TOP_BAND_M]
    if len(below) < MIN_TOP_POINTS:
        return seen_half
    half = (top_z - float(np.median(below))) / 2
    low, high = HALF_RATIO_RANGE
    return half if low * seen_half <= half <= high * seen_half else seen_half


def _bilinear(image: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """(N, C) image values at sub-pixel (u, v); NaN outside the image."""
    h, w = image.shape[:2]
    u, v = uv[:, 0], uv[:, 1]
    inside = (u >= 0) & (u <= w - 1) & (v >= 0) & (v <= h - 1)
    u0 = np.clip(np.floor(u), 0, w - 2).astype(int)
    v0 = np.clip(np.floor(v), 0, h - 2).astype(int)
    du, dv = (u - u0)[:, None], (v - v0)[:, None]
    img = image.reshape(h, w, -1)

    def at(v: np.ndarray, u: np.ndarray) -> np.ndarray:
        return img[v, u].astype(np.float64)

    out = (
        at(v0, u0) * (1 - du) * (1 - dv)
        + at(v0, u0 + 1) * du * (1 - dv)
        + at(v0 + 1, u0) * (1 - du) * dv
        + at(v0 + 1, u0 + 1) * du * dv
    )
    out[~inside] = np.nan
    return out


def _grid_points(face: Face, shift: tuple[float, float], scale: float) -> np.ndarray:
    """(GRID², 3) base-frame sample points, row-major from the face's top-left (m)."""
    step = (np.arange(GRID) + 0.5) / GRID * 2.0 - 1.0  # cell centres in (-1, 1)
    across = (step + shift[0]) * face.half * scale
    down = (-step + shift[1]) * face.half * scale  # row 0 at +up
    a, d = np.meshgrid(across, down)
    return face.center + a.reshape(-1, 1) * face.right + d.reshape(-1, 1) * face.up


def sample_points(
    rgb: np.ndarray,
    depth_m: np.ndarray,
    intrinsics: CameraIntrinsics,
    camera_pose: Pose,
    points: np.ndarray,
) -> np.ndarray:
    """(N,) grey values in [0, 1] at base-frame points (N, 3), NaN where off-image or hidden.

    A point is hidden when the depth reading at its pixel is more than :data:`OCCLUSION_M`
    nearer than the point itself (another object in front); missing depth hides nothing.
    """
    view = cast(Observation, _View(intrinsics, camera_pose))  # project reads the camera only
    uv = project(view, points)
    grey = _bilinear(rgb, uv).mean(axis=-1) / 255.0
    transform = camera_pose.matrix()
    camera_z = (points - transform[:3, 3]) @ transform[:3, 2]
    near = np.rint(uv).astype(int)
    h, w = depth_m.shape
    ok = (near[:, 0] >= 0) & (near[:, 0] < w) & (near[:, 1] >= 0) & (near[:, 1] < h)
    reading = np.zeros(len(points))
    reading[ok] = depth_m[near[ok, 1], near[ok, 0]]
    grey[(reading > 0) & (reading < camera_z - OCCLUSION_M)] = np.nan
    return grey


def sample_face(
    rgb: np.ndarray,
    depth_m: np.ndarray,
    intrinsics: CameraIntrinsics,
    camera_pose: Pose,
    face: Face,
    *,
    shift: tuple[float, float] = (0.0, 0.0),
    scale: float = 1.0,
) -> np.ndarray:
    """(GRID, GRID) grey image of the face, row 0 along ``up``; NaN where not seen."""
    points = _grid_points(face, shift, scale)
    return sample_points(rgb, depth_m, intrinsics, camera_pose, points).reshape(GRID, GRID)


def _face_scores(samples: np.ndarray) -> np.ndarray | None:
    """(26,) best correlation per letter over samples (S, GRID²) and the 4 rotations; None
    when the face is not seen (every row has more than a third of its samples missing:
    hidden behind something, or off the image).

    Missing samples take the row's mean (they add nothing to the correlation); rows with
    more than a third missing or without contrast score 0.
    """
    missing = np.isnan(samples)
    seen = missing.mean(axis=1) < 1 / 3
    if not seen.any():
        return None
    means = np.nanmean(np.where(missing.all(axis=1, keepdims=True), 0.0, samples), axis=1)
    filled = np.where(missing, means[:, None], samples)
    usable = seen & (filled.std(axis=1) > MIN_CONTRAST)
    normalised = _normalise(filled) * usable[:, None]
    scores = np.einsum("lrp,sp->lrs", templates()[:, list(ROTATIONS)], normalised)
    return scores.reshape(len(LETTERS), -1).max(axis=1)


def read_glyph(
    rgb: np.ndarray,
    depth_m: np.ndarray,
    mask: np.ndarray,
    intrinsics: CameraIntrinsics,
    camera_pose: Pose,
) -> GlyphRead:
    """The letter on the cube under ``mask`` (H, W bool) in the view ``rgb`` (H, W, 3 uint8)
    / ``depth_m`` (H, W m along the optical axis, 0 = no return), with ``camera_pose`` the
    camera in the base frame (OpenCV optical). Reads the top face and the side face toward
    the camera (both carry the letter) and averages their per-letter scores over the faces
    that are seen (a face hidden behind another object is evidence of nothing; a blank
    one scores 0).

    Raises :class:`GroundingError` when too few valid depth points rectify the top face.
    """
    faces = block_faces(depth_m, mask, intrinsics, camera_pose)
    per_face = []
    for face in faces:
        points = np.concatenate(
            [
                _grid_points(face, (sx, sy), scale)
                for sx in SHIFTS
                for sy in SHIFTS
                for scale in SCALES
            ]
        )
        samples = sample_points(rgb, depth_m, intrinsics, camera_pose, points)
        scored = _face_scores(samples.reshape(-1, GRID * GRID))
        if scored is not None:
            per_face.append(scored)
    if not per_face:
        raise GroundingError(
            "letter block: neither its top nor its front face is seen (both hidden or off "
            "the image)",
            hint="move what stands in front of the block, or the camera",
        )
    scores = np.mean(per_face, axis=0)
    order = np.argsort(scores)[::-1]
    best, second = float(scores[order[0]]), float(scores[order[1]])
    return GlyphRead(LETTERS[int(order[0])], best, best - second)
