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
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import TypeVar

import numpy as np

from common.contracts.errors import GroundingError, did_you_mean
from common.contracts.observation import CameraIntrinsics, Observation
from common.lib.perception.masks import dilate

T = TypeVar("T")

DEPTH_JUMP_FRACTION = 0.03
"""Neighbouring pixels whose depths differ by more than this fraction are not one surface."""

MIN_INCIDENCE_COS = 0.2
"""Area weights treat surfaces seen more obliquely than ~78° as seen at this angle."""


def pixel_rays(observation: Observation, stride: int = 1) -> np.ndarray:
    """(H, W, 3) camera-frame ray directions with unit z (so ``point = ray · depth``) of every
    ``stride``-th pixel across and down (:func:`camera_rays`; read-only, shared)."""
    return camera_rays(observation.intrinsics, stride)


def camera_rays(intrinsics: CameraIntrinsics, stride: int = 1) -> np.ndarray:
    """:func:`pixel_rays` of a camera, computed once per camera and stride (read-only)."""
    k = intrinsics
    return _rays((k.width, k.height, k.fx, k.fy, k.cx, k.cy), stride)


@lru_cache(maxsize=6)  # a full and a subsampled set for each of a few cameras (7 MB each)
def _rays(camera: tuple[int, int, float, float, float, float], stride: int) -> np.ndarray:
    width, height, fx, fy, cx, cy = camera
    u = np.arange(0, width, stride, dtype=np.float64)
    v = np.arange(0, height, stride, dtype=np.float64)
    uu, vv = np.meshgrid(u, v)
    rays = np.stack([(uu - cx) / fx, (vv - cy) / fy, np.ones_like(uu)], axis=-1)
    rays.flags.writeable = False
    return rays


def backproject(observation: Observation, stride: int = 1) -> np.ndarray:
    """(H, W, 3) base-frame points of every pixel — of every ``stride``-th one across and
    down, the same values as ``backproject(observation)[::stride, ::stride]`` — NaN where
    there is no depth return."""
    depth = observation.depth_m[::stride, ::stride].astype(np.float64)
    points = to_base(observation, pixel_rays(observation, stride) * depth[..., None])
    points[depth <= 0] = np.nan
    return points


def to_base(observation: Observation, camera_points: np.ndarray) -> np.ndarray:
    """Camera-frame points (..., 3) in the base frame, by the observation's camera pose."""
    transform = observation.camera_pose.matrix()
    return camera_points @ transform[:3, :3].T + transform[:3, 3]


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


UNCLAIMED_LABELS = frozenset({"table"})
"""Pixels of these detections are no object's in particular: the table's mask, dilated by a
pixel or two, takes the edge of what stands on it."""
ABOVE_SUPPORT_NOISE_M = 0.012
"""Points this little above the surface an object stands on may be that surface (m): three
sigma of a D435-class camera's depth noise at 1.2 m."""
EDGE_BAND_PX = 3
"""A detector's mask may reach this many pixels past the object's outline (a dilated mask)."""
PAST_WINDOW_PX = 6
"""Pixels of the edge band are compared with the object's inner pixels this close to them."""
SEEN_PAST_M = 0.025
"""An edge pixel this much deeper than every inner pixel near it sees past the object."""


def _window(image: np.ndarray, radius: int, reduce) -> np.ndarray:
    """``reduce`` (np.minimum / np.maximum) of ``image`` over a (2r+1)² square (separable;
    the border is padded with the image's edge values)."""
    out = image
    for axis in (0, 1):
        padded = np.pad(out, [(radius, radius) if a == axis else (0, 0) for a in (0, 1)], "edge")
        n = out.shape[axis]
        acc = np.take(padded, range(0, n), axis=axis)
        for k in range(1, 2 * radius + 1):
            acc = reduce(acc, np.take(padded, range(k, k + n), axis=axis))
        out = acc
    return out


def seen_past(mask: np.ndarray, depth_m: np.ndarray) -> np.ndarray:
    """(H, W) bool: pixels of ``mask``'s edge band that see past the object.

    A detector's mask may be dilated over what lies behind the object's outline, and stereo
    depth puts flying pixels between an edge and its background. Such a pixel lies within
    :data:`EDGE_BAND_PX` of the mask's edge and is deeper, by more than
    :data:`SEEN_PAST_M`, than every inner pixel (:data:`EDGE_BAND_PX` inside the edge)
    within :data:`PAST_WINDOW_PX` — the object's own surface does not fall away that fast
    next to its inside. Edge pixels with no inner pixel near them (a thin handle, a narrow
    end) are compared with the deepest inner pixel of all.
    """
    found = np.zeros(mask.shape, dtype=bool)
    vv, uu = np.nonzero(mask)
    if len(vv) == 0:
        return found
    pad = EDGE_BAND_PX + PAST_WINDOW_PX + 1
    v0, v1 = max(int(vv.min()) - pad, 0), min(int(vv.max()) + pad + 1, mask.shape[0])
    u0, u1 = max(int(uu.min()) - pad, 0), min(int(uu.max()) + pad + 1, mask.shape[1])
    window = mask[v0:v1, u0:u1]
    depth = depth_m[v0:v1, u0:u1].astype(np.float64)
    valid = window & (depth > 0)
    inner = _window(window.astype(np.uint8), EDGE_BAND_PX, np.minimum).astype(bool) & valid
    if not inner.any():
        return found
    inner_depth = np.where(inner, depth, -np.inf)
    deepest_inner = _window(inner_depth, PAST_WINDOW_PX, np.maximum)
    deepest_inner[~np.isfinite(deepest_inner)] = float(depth[inner].max())
    band = valid & ~inner
    found[v0:v1, u0:u1] = band & (depth > deepest_inner + SEEN_PAST_M)
    return found


ISOLATED_M = 0.015
"""Pixels of one mask whose depths are this close belong to one surface patch."""
PATCH_RADIUS_PX = 3
MIN_PATCH_PX = 8
"""A pixel with fewer than this many pixels of its own surface patch (itself included) on the
mask within :data:`PATCH_RADIUS_PX` stands alone: a flying pixel between an edge and its
background, a speck of noise, a glimpse of the table through a gap in the object."""

MIN_KEPT_FRACTION = 0.6
"""A filter that would leave less of an object's pixels than this is not applied."""

MIN_DEPTH_RETURNS = 8
"""An object with fewer depth returns than this, on less than half its mask, is placed by
the depth around it (:meth:`SceneCloud.ranged_object`; so is one with none): a few stray
returns on a dark object are as likely flying pixels as its surface. A small object whose
every pixel returned keeps its own points."""
RANGE_RING_PX = 4
"""Width of the ring around a depth-less object's mask whose depths range it."""
RANGE_NEAR_PERCENTILE = 25.0
"""The range of a depth-less object: this percentile of the ring's depths (its near side:
what the object stands on in front of it, not the background it hides)."""


def isolated(mask: np.ndarray, depth_m: np.ndarray) -> np.ndarray:
    """(H, W) bool: pixels of ``mask`` on a surface patch smaller than the object's own
    surfaces can be (fewer than :data:`MIN_PATCH_PX` mask pixels within
    :data:`PATCH_RADIUS_PX` whose depth lies within :data:`ISOLATED_M` of theirs)."""
    found = np.zeros(mask.shape, dtype=bool)
    vv, uu = np.nonzero(mask)
    if len(vv) == 0:
        return found
    r = PATCH_RADIUS_PX
    v0, v1 = max(int(vv.min()) - r, 0), min(int(vv.max()) + r + 1, mask.shape[0])
    u0, u1 = max(int(uu.min()) - r, 0), min(int(uu.max()) + r + 1, mask.shape[1])
    window = mask[v0:v1, u0:u1] & (depth_m[v0:v1, u0:u1] > 0)
    depth = np.where(window, depth_m[v0:v1, u0:u1].astype(np.float64), np.nan)
    padded = np.pad(depth, r, constant_values=np.nan)
    h, w = depth.shape
    near = np.zeros(depth.shape, dtype=np.int32)
    with np.errstate(invalid="ignore"):
        for dv in range(-r, r + 1):
            for du in range(-r, r + 1):
                other = padded[r + dv : r + dv + h, r + du : r + du + w]
                near += np.abs(other - depth) <= ISOLATED_M
    found[v0:v1, u0:u1] = window & (near < MIN_PATCH_PX)
    return found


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
    ranged: str = ""
    """Empty when the points are the object's own depth returns; else how they were placed
    (see :meth:`SceneCloud.ranged_object`), with the range's uncertainty."""

    def subset(self, keep: np.ndarray) -> ObjectCloud:
        """The cloud of the points where the (N,) mask ``keep`` is true."""
        return replace(
            self,
            points=self.points[keep],
            pixels=self.pixels[keep],
            normals=self.normals[keep],
            weights=self.weights[keep],
        )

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
        full = np.isin(self.observation.segmentation, ids)
        mask = self._on_surface(full & np.isfinite(self.points[..., 0]))
        vv, uu = np.nonzero(mask)
        if len(vv) == 0 or (len(vv) < MIN_DEPTH_RETURNS and len(vv) < 0.5 * full.sum()):
            cloud = self.ranged_object(label, ids)
            self._objects[label] = cloud
            return cloud
        cloud = self._cloud(
            label,
            ids,
            rows_cols=(vv, uu),
            points=self.points[vv, uu],
            normals=self._normals_at(vv, uu),
        )
        self._objects[label] = cloud
        return cloud

    def _cloud(
        self,
        label: str,
        ids: list[int],
        *,
        rows_cols: tuple[np.ndarray, np.ndarray],
        points: np.ndarray,
        normals: np.ndarray,
        ranged: str = "",
    ) -> ObjectCloud:
        """The :class:`ObjectCloud` of ``label`` from its pixels (image rows, columns) and
        their points and normals."""
        vv, uu = rows_cols
        return ObjectCloud(
            label=label,
            segment_id=ids[0],
            points=points,
            pixels=np.column_stack([uu, vv]),
            normals=normals,
            weights=area_weights(points, normals, self.camera),
            camera=self.camera,
            ranged=ranged,
        )

    def ranged_object(self, label: str, ids: list[int]) -> ObjectCloud:
        """The object's mask placed at the range of what lies around it, for an object with
        fewer than :data:`MIN_DEPTH_RETURNS` depth returns of its own.

        Stereo depth returns nothing on dark or shiny surfaces (a black nut), yet the
        detector's mask still says where the object is: each of its pixels lies on a ray
        from the camera. The object touches or stands among the surfaces just around its
        mask (what it sits on, the post through it) and hides what lies behind it, so its
        range is the near side of the depths in a ring :data:`RANGE_RING_PX` wide around
        the mask: their :data:`RANGE_NEAR_PERCENTILE`-th percentile (the object's own few
        returns count with them). Every mask pixel gets that depth (a patch facing the
        camera, no normals). The uncertainty stated in :attr:`ObjectCloud.ranged` is the
        spread of those depths about the range (the larger of its gaps to their 10th
        percentile and to their median): about the object's own depth, a few centimetres
        where it stands in front of a far background.

        Raises :class:`GroundingError` when the mask is empty or the ring has fewer than
        :data:`MIN_DEPTH_RETURNS` returns (nothing around the object to range it by)."""
        segmentation = self.observation.segmentation
        depth = self.observation.depth_m.astype(np.float64)
        mask = np.isin(segmentation, ids)
        if not mask.any():
            raise GroundingError(f"object {label!r} has no pixels in the view")
        ring = dilate(mask, RANGE_RING_PX) & ~mask & (depth > 0)
        ring &= ~np.isin(segmentation, self.segment_ids("robot"))
        near = np.concatenate([depth[ring], depth[mask & (depth > 0)]])
        if len(near) < MIN_DEPTH_RETURNS:
            raise GroundingError(
                f"object {label!r} has no depth returns in the view, and too few around its "
                f"mask ({len(near)}) to range it by what it stands among"
            )
        z = float(np.percentile(near, RANGE_NEAR_PERCENTILE))
        spread = z - float(np.percentile(near, 10.0))
        spread = max(spread, float(np.percentile(near, 50.0)) - z)
        vv, uu = np.nonzero(mask)
        points = to_base(self.observation, pixel_rays(self.observation)[vv, uu] * z)
        return self._cloud(
            label,
            ids,
            rows_cols=(vv, uu),
            points=points,
            normals=np.full(points.shape, np.nan),
            ranged=(
                f"no depth on its mask ({int(mask.sum())} px): placed at the near side of the "
                f"depth around it, {z:.3f} m ± {spread * 1000:.0f} mm along the view"
            ),
        )

    def region(self, label: str, mask: np.ndarray) -> ObjectCloud | None:
        """The points of the pixels of ``mask`` that have depth, as one cloud called
        ``label`` (segment id −1: pixels no detector mask claimed, say); None when none of
        them has depth."""
        vv, uu = np.nonzero(mask & np.isfinite(self.points[..., 0]))
        if len(vv) == 0:
            return None
        points = self.points[vv, uu]
        return self._cloud(
            label, [-1], rows_cols=(vv, uu), points=points, normals=self._normals_at(vv, uu)
        )

    def unclaimed_mask(self, label: str, margin_px: int) -> np.ndarray:
        """(H, W) the pixels within ``margin_px`` (4-neighbour steps) of the mask of ``label``
        that no detected object claims: unlabelled ones and those of
        :data:`UNCLAIMED_LABELS` (a detector's mask eroded by a pixel or two leaves an
        object's edge, or a thin part of it, to them)."""

        def compute() -> np.ndarray:
            segmentation = self.observation.segmentation
            claimed_by_none = [sid for sid, name in self.labels.items() if name in UNCLAIMED_LABELS]
            unclaimed = (segmentation < 0) | np.isin(segmentation, claimed_by_none)
            return dilate(self.mask(label), margin_px) & unclaimed

        return self.memoised(("unclaimed_mask", label, margin_px), compute)

    def unclaimed_near(self, label: str, margin_px: int) -> ObjectCloud | None:
        """The points of :meth:`unclaimed_mask` (None when none of them has depth)."""
        return self.memoised(
            ("unclaimed_near", label, margin_px),
            lambda: self.region(
                f"{label} (unclaimed around it)", self.unclaimed_mask(label, margin_px)
            ),
        )

    def _on_surface(self, mask: np.ndarray) -> np.ndarray:
        """``mask`` without the pixels that see past the object or stand alone (see
        :func:`seen_past`, :func:`isolated`); a step that would leave less than
        :data:`MIN_KEPT_FRACTION` of the pixels is skipped (a tiny or broken-up object)."""
        depth = self.observation.depth_m
        for drop in (seen_past, isolated):
            kept = mask & ~drop(mask, depth)
            if kept.sum() >= MIN_KEPT_FRACTION * mask.sum():
                mask = kept
        return mask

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
