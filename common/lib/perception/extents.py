"""The one object measurer: top, bottom, support, underside, footprint, widths, centre.

Used by the Vision Module and the heuristic agents alike (robot base frame, metres, angles
about world z from world x). Single view: an object is seen from one side, so its extents
are what the camera sees, made robust where one stray pixel could decide:

* ``top_z`` / ``bottom_z``: the 99.5th / 0.5th percentile of the visible points' heights;
* ``support_z``: the surface the object stands on — the median height of the pixels in a
  ring around its mask that are not above its lowest point (measured on the segments around
  it, not on the object);
* ``underside_z``: where its underside is — on the support when the lowest visible point is
  near it (within 30 % of the height) or the footprint is round (a ball's lower half is
  hidden), else that lowest point (a handset held up by its cradle);
* ``footprint``: the minimum-area rectangle around the horizontal projection of the visible
  points (vertical faces toward the camera and top edges give the outline of a box or a
  container) that stand above the support by more than the depth noise measured around it,
  when most do (a detector's mask spilt past the outline takes points of the surface beside
  it, lateral to the view, that no depth test tells from the object's foot); completed under
  objects lying on it; the same points give ``width_m`` (the narrowest width), ``width_yaw``
  (the direction across it: the way a parallel gripper pinches it), ``length_m`` (the
  widest) and ``roundness`` (their ratio: 1 for a circle, 0.71 for a square);
* ``center``: the footprint's centre at ``mid_z``, halfway between underside and top (a
  body's middle); ``visible_mid_z`` is halfway between the lowest and highest visible points
  (the middle of a face as seen).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from common.contracts.errors import GroundingError
from common.lib.perception.masks import dilate
from common.lib.perception.pointcloud import ABOVE_SUPPORT_NOISE_M, ObjectCloud, SceneCloud
from common.lib.perception.shapes import OrientedRect, calipers, min_area_rect
from common.lib.perception.words import words_of

TOP_PERCENTILE, BOTTOM_PERCENTILE = 99.5, 0.5
"""The top and the bottom of an object: these percentiles of its visible points' heights."""


@dataclass(frozen=True)
class ObjectExtents:
    """What one view tells about an object's size and place (m, base frame).

    * ``top_z`` / ``bottom_z``: highest / lowest visible point (robust percentiles);
    * ``support_z``: height of the surface around and below the object (the table, a board);
    * ``footprint``: minimum-area rectangle of the visible points seen from above;
    * ``width_m`` / ``width_yaw`` / ``length_m``: the narrowest width, the direction across
      it (rad about world z, in [0, π)) and the widest width (a square's diagonal);
    * ``height_m``: ``top_z − support_z``, the object's height above what it stands on;
    * ``hidden_by``: objects lying on it whose hidden part the footprint includes.
    """

    label: str
    top_z: float
    bottom_z: float
    support_z: float
    footprint: OrientedRect
    width_m: float
    width_yaw: float
    length_m: float
    n_points: int
    hidden_by: tuple[str, ...] = ()

    @property
    def height_m(self) -> float:
        """Height above the support (m)."""
        return self.top_z - self.support_z

    @property
    def footprint_center(self) -> np.ndarray:
        """(x, y) of the footprint's centre (m)."""
        return self.footprint.center

    @property
    def size_xy(self) -> np.ndarray:
        """Footprint side lengths (m), longest first."""
        return np.sort(2.0 * self.footprint.half)[::-1]

    @property
    def roundness(self) -> float:
        """Narrowest over widest width (1 for a circle, 0.71 for a square)."""
        return self.width_m / max(self.length_m, 1e-9)

    @property
    def underside_z(self) -> float:
        """Height of the object's underside (m): the support when the lowest visible point
        is near it or the footprint is round, else that point (see the module docstring)."""
        gap = self.bottom_z - self.support_z
        near = gap <= STANDING_GAP_FRACTION * max(self.height_m, 1e-3)
        if near or self.roundness >= ROUND_FOOTPRINT:
            return min(self.support_z, self.bottom_z)
        return self.bottom_z

    @property
    def mid_z(self) -> float:
        """Halfway between underside and top (m)."""
        return 0.5 * (self.underside_z + self.top_z)

    @property
    def visible_mid_z(self) -> float:
        """Halfway between the lowest and highest visible points (m): the middle of what the
        camera sees of a vertical face."""
        return 0.5 * (self.bottom_z + self.top_z)

    @property
    def center(self) -> np.ndarray:
        """(x, y, z): the footprint's centre at :attr:`mid_z` (m)."""
        x, y = self.footprint.center
        return np.array([x, y, self.mid_z])


STANDING_GAP_FRACTION = 0.3
"""A lowest visible point less than this fraction of the height above the support: the
object stands on the support (its underside is just hidden)."""
ROUND_FOOTPRINT = 0.8
"""A footprint this round whose bottom is hidden is a round body resting on the support."""


def extent_along(cloud: ObjectCloud, yaw: float) -> float:
    """Horizontal extent (m) of the object's visible points along the direction ``yaw``
    (rad about world z from world x)."""
    projection = cloud.points[:, :2] @ np.array([np.cos(yaw), np.sin(yaw)])
    return float(projection.max() - projection.min())


def outline(cloud: ObjectCloud, xy: np.ndarray | None = None) -> dict[str, object]:
    """The footprint (minimum-area rectangle) and the widths of the object's visible points
    seen from above (or of the horizontal points ``xy`` standing for them), as the
    :class:`ObjectExtents` fields ``footprint``, ``width_m``, ``width_yaw``, ``length_m``."""
    xy = cloud.points[:, :2] if xy is None else xy
    rect, widths = min_area_rect(xy), calipers(xy)
    if rect is None or widths is None:
        raise GroundingError(
            f"object {cloud.label!r} has too few visible points ({len(cloud)}) for a footprint"
        )
    return {
        "footprint": rect,
        "width_m": widths.width_m,
        "width_yaw": widths.width_yaw,
        "length_m": widths.length_m,
    }


SUPPORT_BAND_PX = 6
"""Width of the ring of pixels around an object's mask where its support is looked for."""
SUPPORT_ABOVE_BOTTOM_M = 0.01
"""Ring points more than this above the object's lowest point are neighbours, not support."""


def _support_ring(scene: SceneCloud, cloud: ObjectCloud) -> tuple[np.ndarray, tuple[slice, slice]]:
    """The ring around the object's mask whose pixels are not above its lowest visible point
    (the surface it stands on): the (h, w) ring mask and the image window it lies in."""
    bottom = float(np.percentile(cloud.points[:, 2], BOTTOM_PERCENTILE))
    mask = scene.observation.segmentation == cloud.segment_id
    u, v = cloud.pixels[:, 0], cloud.pixels[:, 1]
    pad = SUPPORT_BAND_PX + 1
    window = (
        slice(max(int(v.min()) - pad, 0), int(v.max()) + pad + 1),
        slice(max(int(u.min()) - pad, 0), int(u.max()) + pad + 1),
    )
    inside = mask[window]
    z = scene.points[window][..., 2]
    ring = dilate(inside, SUPPORT_BAND_PX) & ~inside
    return ring & np.isfinite(z) & (z <= bottom + SUPPORT_ABOVE_BOTTOM_M), window


def support_height(scene: SceneCloud, cloud: ObjectCloud) -> float:
    """Height (m) of the surface the object stands on: the median height of the pixels in a
    ring around its mask that are not above its lowest visible point; the lowest visible point
    itself when the ring shows nothing below it."""
    ring, window = _support_ring(scene, cloud)
    if not ring.any():
        return float(np.percentile(cloud.points[:, 2], BOTTOM_PERCENTILE))
    return float(np.median(scene.points[window][..., 2][ring]))


def depth_noise_m(scene: SceneCloud, label: str) -> float:
    """The depth noise (m, 1σ) near the object labelled ``label``, measured on the surface
    around it: the robust spread (1.4826 · MAD / √2) of the depth differences between
    horizontally adjacent ring pixels. A smooth surface, tilted or curved, differs little from
    pixel to pixel, so what remains is the sensor's noise; 0 for a noiseless depth image or
    where the ring is too small to tell."""

    def measure() -> float:
        ring, window = _support_ring(scene, scene.object(label))
        depth = scene.observation.depth_m[window].astype(float)
        pairs = ring[:, 1:] & ring[:, :-1] & (depth[:, 1:] > 0) & (depth[:, :-1] > 0)
        if pairs.sum() < NOISE_MIN_POINTS:
            return 0.0
        steps = (depth[:, 1:] - depth[:, :-1])[pairs]
        return 1.4826 * float(np.median(np.abs(steps - np.median(steps)))) / np.sqrt(2.0)

    return scene.memoised(("depth_noise_m", label), measure)


NOISE_MIN_POINTS = 30
"""Fewer adjacent ring pixel pairs than this give no noise estimate."""


POST_NEAR_M = 0.05
"""A nut's post (its bolt) is a segment with points this close to the nut, horizontally."""
POST_BASE_PERCENTILE = 90.0


def _post_base(scene: SceneCloud, cloud: ObjectCloud) -> float:
    """For a nut, the top of its bolt's base below it (the 90th percentile of the heights of
    the bolt's points within :data:`POST_NEAR_M` of the nut, below the nut's lowest visible
    point); +inf for anything else or when no such points are seen.

    A detector's nut mask may be a sliver of the nut (eroded, partly missed, no depth on a
    black nut): the ring around it, where :func:`support_height` looks, is then the nut's own
    unlisted pixels and the post, well above what the nut rests on. The bolt's base plate
    (or the bolt's own lower part) is seen around the nut and measured on its own points.
    The bolt is the segment, not the nut's nor the table's or the robot's, whose points rise
    above the nut's top near it."""
    if "nut" not in words_of(cloud.label):
        return float("inf")
    centre = np.median(cloud.points, axis=0)
    bottom = float(np.percentile(cloud.points[:, 2], BOTTOM_PERCENTILE))
    top = float(np.percentile(cloud.points[:, 2], TOP_PERCENTILE))
    found = float("inf")
    for sid, name in scene.labels.items():
        if sid == cloud.segment_id or name in ("table", "robot") or "nut" in words_of(name):
            continue
        mask = scene.observation.segmentation == sid
        points = scene.points[mask]
        points = points[np.isfinite(points[:, 0])]
        near = points[np.linalg.norm(points[:, :2] - centre[:2], axis=1) <= POST_NEAR_M]
        if len(near) < NOISE_MIN_POINTS or float(near[:, 2].max()) <= top:
            continue
        below = near[near[:, 2] < bottom, 2]
        if len(below) >= NOISE_MIN_POINTS:
            found = min(found, float(np.percentile(below, POST_BASE_PERCENTILE)))
    return found


def visible_extents(scene: SceneCloud, label: str) -> ObjectExtents:
    """The extents of exactly what is visible of the object labelled ``label``."""
    return scene.memoised(("visible_extents", label), lambda: _visible_extents(scene, label))


def _visible_extents(scene: SceneCloud, label: str) -> ObjectExtents:
    cloud = scene.object(label)
    z = cloud.points[:, 2]
    support_z = min(support_height(scene, cloud), _post_base(scene, cloud))
    return ObjectExtents(
        label=label,
        top_z=float(np.percentile(z, TOP_PERCENTILE)),
        bottom_z=float(np.percentile(z, BOTTOM_PERCENTILE)),
        support_z=support_z,
        n_points=len(cloud),
        **outline(cloud, standing_xy(scene, cloud, support_z)),  # type: ignore[arg-type]
    )


STANDING_FRACTION = 0.5
"""The footprint is drawn from the points above the support when at least this fraction of
the visible points are; a flatter object (a tie, a sheet) keeps all of them."""
SUPPORT_BAND_SIGMAS = 3.0
"""Points within this many depth-noise sigmas of the support may be the support itself."""
MIN_SUPPORT_BAND_M = 0.002
"""The least such band (m): noiseless depth still puts a surface's pixels a hair apart."""


def standing_xy(scene: SceneCloud, cloud: ObjectCloud, support_z: float) -> np.ndarray:
    """(N, 2) horizontal positions of the object's points the footprint is drawn from (m):
    those above ``support_z`` by more than the depth noise measured around the object
    (:data:`SUPPORT_BAND_SIGMAS` · :func:`depth_noise_m`, at least
    :data:`MIN_SUPPORT_BAND_M`, at most :data:`ABOVE_SUPPORT_NOISE_M`) when they are at
    least :data:`STANDING_FRACTION` of its visible points, else all of them."""
    noise = SUPPORT_BAND_SIGMAS * depth_noise_m(scene, cloud.label)
    band = float(np.clip(noise, MIN_SUPPORT_BAND_M, ABOVE_SUPPORT_NOISE_M))
    above = cloud.points[:, 2] > support_z + band
    if above.sum() >= STANDING_FRACTION * len(cloud):
        return cloud.points[above, :2]
    return cloud.points[:, :2]


OCCLUSION_DEPTH_M = 0.005
MIN_OCCLUDING_PIXELS = 10
NOT_RESTING = frozenset({"table", "robot"})
"""Labels never taken for an object lying on another (the support itself, the arm)."""


def occluding_pixels(scene: SceneCloud, label: str, other: str) -> int:
    """How many pixels of ``label``'s outline border a pixel of ``other`` nearer the camera
    (by more than :data:`OCCLUSION_DEPTH_M`): how much of ``label`` ``other`` hides."""
    seg = scene.observation.segmentation
    depth = scene.observation.depth_m
    mine = np.isin(seg, scene.segment_ids(label))
    theirs = np.isin(seg, scene.segment_ids(other))
    count = np.zeros(seg.shape, dtype=bool)
    for axis in (0, 1):
        for shift in (1, -1):
            their_depth = np.roll(depth, shift, axis=axis)
            hidden = np.roll(theirs, shift, axis=axis) & (their_depth < depth - OCCLUSION_DEPTH_M)
            count |= mine & hidden
    return int(count.sum())


def _distance_to_rect(rect: OrientedRect, xy: np.ndarray) -> float:
    outside = np.maximum(np.abs(rect.local(xy[None, :])[0]) - rect.half, 0.0)
    return float(np.linalg.norm(outside))


def resting_on(scene: SceneCloud, label: str, base: ObjectExtents | None = None) -> list[str]:
    """Labels of the objects lying on top of ``label`` that hide part of it from the camera.

    An object rests on another when its lowest point is within the top quarter of the
    other's height (or up to 2 cm above its top), its footprint centre lies over the other's
    footprint, and it hides at least :data:`MIN_OCCLUDING_PIXELS` of the other's outline.
    """
    base = base or visible_extents(scene, label)
    found = []
    for other in sorted(set(scene.labels.values()) - {label, *NOT_RESTING}):
        try:
            cloud = scene.object(other)
        except GroundingError:
            continue
        bottom = float(np.percentile(cloud.points[:, 2], BOTTOM_PERCENTILE))
        if not base.top_z - 0.25 * base.height_m <= bottom <= base.top_z + 0.02:
            continue
        if occluding_pixels(scene, label, other) < MIN_OCCLUDING_PIXELS:
            continue
        if (
            _distance_to_rect(base.footprint, visible_extents(scene, other).footprint.center)
            <= 0.02
        ):
            found.append(other)
    return found


def object_extents(scene: SceneCloud, label: str, *, amodal: bool = True) -> ObjectExtents:
    """The extents of the object labelled ``label`` (an exact segment label).

    With ``amodal`` (the default), the footprint also covers what objects lying on top of it
    hide (:func:`resting_on`): the visible outline mirrored through the centre of each such
    object is added, on the assumption that a thing put on another is put near its middle
    (a handset on its base, a lid on a box). Without it, only the visible points count.
    Computed once per scene and label.
    """
    if not amodal:
        return visible_extents(scene, label)
    return scene.memoised(("object_extents", label), lambda: _amodal_extents(scene, label))


def _amodal_extents(scene: SceneCloud, label: str) -> ObjectExtents:
    visible = visible_extents(scene, label)
    covers = resting_on(scene, label, visible)
    if not covers:
        return visible
    xy = standing_xy(scene, scene.object(label), visible.support_z)
    mirrored = [2.0 * visible_extents(scene, other).footprint.center - xy for other in covers]
    return dataclasses.replace(
        visible, hidden_by=tuple(covers), **outline(scene.object(label), np.vstack([xy, *mirrored]))
    )
