"""Where a part of an object is: body centre, top, faces, ends, surfaces (base frame, m).

Each function takes an :class:`~services.grounding.objects.ObjectView` and returns a
:class:`PartPoint`: the point, how many visible points decided it, and a note saying how it
was computed (the evidence a person reads). Containers and tools live in
:mod:`services.grounding.containers` and :mod:`services.grounding.tools`.

Directions: ``left``/``right`` are the robot's (world +y / −y); ``front``/``back`` are the
camera's (the side of the object facing the camera / facing away).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from common.contracts.errors import GroundingError
from common.lib.perception.bulk import fitted_bulk
from common.lib.perception.extents import object_extents
from common.lib.perception.keypoint_names import SideWord as Side
from common.lib.perception.shapes import min_area_rect
from common.lib.perception.words import words_of
from services.grounding.objects import ObjectView

TOP_SEARCH_RADII_M = (0.01, 0.02, 0.04, 0.08)
"""Radii around the footprint centre searched, in order, for the object's top surface."""
TOP_MIN_POINTS = 8
TOP_BAND_M = 0.01
TOP_BAND_FRACTION = 0.25
"""The top region of an object: points within 1 cm (or a quarter of its height) of its top."""
FACE_BIN_M = 0.005
FACE_NORMAL_COS = float(np.cos(np.radians(35.0)))
SURFACE_COS = float(np.cos(np.radians(45.0)))

SIDES: tuple[Side, ...] = ("left", "right", "front", "back")


@dataclass(frozen=True)
class PartPoint:
    """A computed keypoint with its evidence."""

    position: np.ndarray
    n_points: int
    note: str


def side_direction(view: ObjectView, side: Side, at: np.ndarray) -> np.ndarray:
    """Unit horizontal direction (base xy) of ``side`` as seen from ``at``."""
    if side == "left":
        return np.array([0.0, 1.0])
    if side == "right":
        return np.array([0.0, -1.0])
    toward = view.toward_camera_xy(at)
    if side == "front":
        return toward
    if side == "back":
        return -toward
    raise GroundingError(f"unknown side {side!r}; valid: {', '.join(SIDES)}")


def body_center(view: ObjectView) -> PartPoint:
    """The centre of the object's bulk: a sphere's centre when the visible points are
    mostly one sphere (refitted touching the surface below when it rests on it); an
    ellipsoid's when they all lie on one upright ellipsoid; else the
    centre of its top region seen from above (a single view shows the whole top of a box, a
    can or a lying fruit, but not its far side), at the extents' mid height (halfway between
    its underside and its top)."""
    bulk = fitted_bulk(view.scene, view.label)
    if bulk is not None:
        return PartPoint(bulk.center, bulk.n_points, bulk.note)
    extents = view.extents
    top_band = min(TOP_BAND_M, TOP_BAND_FRACTION * max(extents.height_m, 1e-3))
    top = view.points[:, 2] >= extents.top_z - top_band
    rect = min_area_rect(view.points[top, :2]) if top.sum() >= TOP_MIN_POINTS else None
    centre = rect.center if rect is not None else extents.footprint.center
    return PartPoint(
        np.array([centre[0], centre[1], extents.mid_z]),
        len(view.cloud),
        f"centre of the top {top_band * 100:.1f} cm seen from above, halfway between bottom "
        f"({extents.underside_z:.3f} m) and top ({extents.top_z:.3f} m)",
    )


POST_ABOVE_M = 0.01
"""A post through a nut rises at least this far above the nut's top."""
POST_CAP_M = 0.006
"""The top cap of a post: its points within this of its highest point."""
POST_MIN_POINTS = 30
POST_AGREE_M = 0.01
"""The post's footprint centre counts with its cap's centre when the two are this close."""


@dataclass(frozen=True)
class PostAxis:
    """The axis of the post a nut is threaded on: its (x, y) and how it was found."""

    xy: np.ndarray
    how: str


def post_axis(view: ObjectView) -> PostAxis | None:
    """The axis of the post (a bolt) a nut is threaded on, or None when no such post is
    seen.

    A camera sees only the near side of a nut, so the centre of its visible points lies a
    good part of its radius toward the camera (and a nut with no depth of its own is placed
    on its front, :meth:`~common.lib.perception.pointcloud.SceneCloud.ranged_object`). Its
    axis is its bolt's: the segment (another detection, one per segment: two bolts share
    a label) whose footprint holds the nut's centre and whose points rise at least
    :data:`POST_ABOVE_M` over the nut's top. The axis is the centre of the post's top cap
    (its points within :data:`POST_CAP_M` of its top, seen from above: a whole disc), averaged
    with the centre of the bolt's footprint (its base plate) where the two agree within
    :data:`POST_AGREE_M` (a footprint stretched by a neighbour's pixels does not)."""
    if "nut" not in words_of(view.label):
        return None
    scene = view.scene
    centre = view.extents.footprint.center
    nut_top = view.extents.top_z
    segmentation = scene.observation.segmentation
    best: tuple[float, PostAxis] | None = None
    for sid, name in scene.labels.items():
        if name in (view.label, "table", "robot") or "nut" in words_of(name):
            continue
        mask = (segmentation == sid) & np.isfinite(scene.points[..., 0])
        if mask.sum() < POST_MIN_POINTS:
            continue
        points = scene.points[mask]
        rect = min_area_rect(points[:, :2])
        if rect is None or (np.abs(rect.local(centre[None, :])[0]) > rect.half + ADJOIN_M).any():
            continue
        top = float(np.percentile(points[:, 2], 99.5))
        if top < nut_top + POST_ABOVE_M:
            continue
        cap = points[points[:, 2] >= top - POST_CAP_M, :2].mean(axis=0)
        axis, how = cap, f"the {name}'s top cap"
        if np.linalg.norm(rect.center - cap) <= POST_AGREE_M:
            axis, how = 0.5 * (cap + rect.center), f"the {name}'s top cap and footprint"
        distance = float(np.linalg.norm(axis - centre))
        if best is None or distance < best[0]:
            best = (distance, PostAxis(axis, how))
    return None if best is None else best[1]


def top_center(view: ObjectView) -> PartPoint:
    """The top surface above the footprint centre: the highest points near the vertical
    through the centre (the search widens when something lies on the object there). A nut
    threaded on a post is centred on the post's axis (:func:`post_axis`)."""
    centre = view.extents.footprint.center
    post = post_axis(view)
    if post is not None:
        # the height stays the one the nut's extents give (what the skill's parameters
        # measured the grasp from): only where the nut is across is corrected
        return PartPoint(
            np.array([post.xy[0], post.xy[1], view.extents.top_z]),
            len(view.cloud),
            f"on the axis of {post.how}, at the top of its points",
        )
    distance = np.linalg.norm(view.points[:, :2] - centre, axis=1)
    for radius in TOP_SEARCH_RADII_M:
        near = distance <= radius
        if near.sum() >= TOP_MIN_POINTS:
            z = float(np.percentile(view.points[near, 2], 95))
            return PartPoint(
                np.array([centre[0], centre[1], z]),
                int(near.sum()),
                f"footprint centre, top of the points within {radius * 100:.0f} cm of it",
            )
    z = view.extents.top_z
    return PartPoint(
        np.array([centre[0], centre[1], z]), len(view.cloud), "footprint centre at top height"
    )


def _face_offset(view: ObjectView, normal_xy: np.ndarray, fallback: float) -> tuple[float, int]:
    """Offset along ``normal_xy`` of the dominant vertical face facing that way: the most
    populated 5 mm slab of points whose pixel normals face that way (a handle in front of a
    panel is a smaller slab)."""
    normals = view.cloud.normals
    facing = np.isfinite(normals[:, 0]) & (normals[:, :2] @ normal_xy >= FACE_NORMAL_COS)
    if facing.sum() < TOP_MIN_POINTS:
        return fallback, 0
    offsets = view.points[facing, :2] @ normal_xy
    weights = view.cloud.weights[facing]
    bins = np.floor(offsets / FACE_BIN_M).astype(int)
    labels, inverse = np.unique(bins, return_inverse=True)
    totals = np.bincount(inverse, weights=weights)
    best = labels[int(np.argmax(totals))]
    slab = np.abs(bins - best) <= 1
    return float(np.average(offsets[slab], weights=weights[slab])), int(slab.sum())


ADJOIN_M = 0.03
"""Footprints closer than this touch: one object is mounted on, or slides out of, the other."""
STICKS_OUT_M = 0.03
"""A part sticks out of the body it adjoins when its points reach this much farther."""
REACH_PERCENTILE = 98.0
MOUNTED_M = 0.02
"""A part that sticks out less than :data:`STICKS_OUT_M` (a button on a panel) is mounted
on the body's face whose plane its middle lies within this of (the part's own depth, the
body's mask spilling over the part, depth noise): the other sides of the body are far."""
NOT_ADJOINING = frozenset({"table", "robot"})


def _reach(points: np.ndarray, normal: np.ndarray) -> float:
    """How far the points reach along the horizontal ``normal`` (a robust maximum: stray
    depth pixels lie behind an object's edges, along the camera's rays, not in front)."""
    return float(np.percentile(points[:, :2] @ normal, REACH_PERCENTILE))


def adjoining_front(view: ObjectView) -> np.ndarray | None:
    """The outward normal of the object's front judged by the object it adjoins, or None
    (base xy).

    A part that sticks out of the body it belongs to (a drawer out of its cabinet; the
    part is the lower of the two) shows its front where it sticks out; the body's front is
    the side that part sticks out of. A part that sticks out little (a button) faces the way
    of the body's face it sits on. Only the
    footprint sides that face the camera count (a front is seen)."""
    rect = view.extents.footprint
    toward = view.toward_camera_xy(np.array([*rect.center, 0.0]))
    sides = [rect.axes[k] * sign for k in range(2) for sign in (1.0, -1.0)]
    sides = [n for n in sides if n @ toward > 0.0]
    best: tuple[float, np.ndarray] | None = None
    mounted: tuple[float, np.ndarray] | None = None
    for other in sorted(set(view.scene.labels.values()) - {view.label, *NOT_ADJOINING}):
        try:
            their_extents = object_extents(view.scene, other)
            their_points = view.scene.object(other).points
        except GroundingError:
            continue
        theirs = their_extents.footprint
        corners = rect.corners()
        outside = np.maximum(np.abs(theirs.local(corners)) - theirs.half, 0.0)
        if (
            float(np.linalg.norm(outside, axis=1).min()) > ADJOIN_M
            and not (np.abs(theirs.local(rect.center[None, :])[0]) <= theirs.half).all()
        ):
            continue
        smaller = view.extents.top_z < their_extents.top_z  # a part stays within its body
        middle = np.median(view.points[:, :2], axis=0)
        for normal in sides:
            out = _reach(view.points, normal) - _reach(their_points, normal)
            score = out if smaller else -out
            if score >= STICKS_OUT_M and (best is None or score > best[0]):
                best = (score, normal)
            if smaller:
                gap = abs(float(middle @ normal) - _reach(their_points, normal))
                if gap <= MOUNTED_M and (mounted is None or gap < mounted[0]):
                    mounted = (gap, normal)
    if best is None and mounted is not None:
        return mounted[1]
    return None if best is None else best[1]


def _face_span(view: ObjectView, normal_xy: np.ndarray) -> tuple[float, float] | None:
    """The middle and the half width, across the face, of the points on the face plane
    facing ``normal_xy`` (5th–95th percentile), or None when too few are seen."""
    normals = view.cloud.normals
    facing = np.isfinite(normals[:, 0]) & (normals[:, :2] @ normal_xy >= FACE_NORMAL_COS)
    if facing.sum() < TOP_MIN_POINTS:
        return None
    plane, _ = _face_offset(view, normal_xy, 0.0)
    on = facing & (np.abs(view.points[:, :2] @ normal_xy - plane) <= 2 * FACE_BIN_M)
    if on.sum() < TOP_MIN_POINTS:
        return None
    tangent = np.array([-normal_xy[1], normal_xy[0]])
    low, high = np.percentile(view.points[on, :2] @ tangent, [5.0, 95.0])
    return float(0.5 * (low + high)), float(0.5 * (high - low))


def face_center(view: ObjectView, side: Side) -> PartPoint:
    """The centre of the object's vertical face on ``side``: the footprint side facing that
    way, moved onto the dominant visible face plane, at the object's mid-height. The front
    of an object that adjoins another is the side :func:`adjoining_front` gives (a camera
    seeing two sides of a drawer cannot tell its front by which faces it more), its middle
    the middle of the points seen on that face plane (stray depth pixels widen a footprint)."""
    rect = view.extents.footprint
    direction = side_direction(view, side, np.array([*rect.center, 0.0]))
    adjoining = adjoining_front(view) if side == "front" else None
    if adjoining is not None:
        direction = adjoining
    midpoint, normal = rect.side_midpoint(direction)
    offset = float(midpoint @ normal)
    plane, n = _face_offset(view, normal, offset)
    xy = midpoint + normal * (plane - offset)
    span = _face_span(view, normal) if adjoining is not None else None
    if span is not None:
        tangent = np.array([-normal[1], normal[0]])
        xy = xy + tangent * (span[0] - float(xy @ tangent))
    note = f"{side} face of the footprint" + (
        f", on the visible face plane ({n} points)" if n else " (face not visible)"
    )
    return PartPoint(
        np.array([xy[0], xy[1], view.extents.visible_mid_z]), n or len(view.cloud), note
    )


def end_point(view: ObjectView, side: Side) -> PartPoint:
    """The end of the object on ``side``: along the footprint axis closest to that
    direction, at the footprint's middle across and the object's mid-height."""
    rect = view.extents.footprint
    direction = side_direction(view, side, np.array([*rect.center, 0.0]))
    midpoint, _ = rect.side_midpoint(direction)
    return PartPoint(
        np.array([midpoint[0], midpoint[1], view.extents.visible_mid_z]),
        len(view.cloud),
        f"{side} end of the footprint along its {'long' if _is_long(rect, direction) else 'short'}"
        " axis",
    )


def _is_long(rect, direction: np.ndarray) -> bool:
    k = int(np.argmax(np.abs(rect.axes @ direction)))
    return bool(rect.half[k] >= rect.half[1 - k])


def surface_center(view: ObjectView) -> PartPoint:
    """The area-weighted centre of the object's upward-facing surface (flat things: a tie,
    a scribble on a board); all visible points when nothing faces up."""
    normals = view.cloud.normals
    up = np.isfinite(normals[:, 2]) & (normals[:, 2] >= SURFACE_COS)
    mask = up if up.sum() >= TOP_MIN_POINTS else np.ones(len(view.cloud), dtype=bool)
    centre = np.average(view.points[mask], axis=0, weights=view.cloud.weights[mask])
    return PartPoint(
        centre,
        int(mask.sum()),
        "area-weighted centre of the upward-facing surface"
        if up.sum() >= TOP_MIN_POINTS
        else "area-weighted centre of the visible points (nothing faces up)",
    )


def bottom_center(view: ObjectView) -> PartPoint:
    """The centre of the object's underside: the footprint centre at the height it stands
    at (the extents' underside)."""
    centre = view.extents.footprint.center
    z = view.extents.underside_z
    return PartPoint(
        np.array([centre[0], centre[1], z]), len(view.cloud), "footprint centre at the bottom"
    )
