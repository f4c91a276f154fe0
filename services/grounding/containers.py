"""Containers and their parts: rim, inside (floor), lip (the open side), handle.

A container is seen as walls around a floor. Seen from straight above (a height map of 5 mm
cells, see :func:`common.lib.perception.heightmap.height_map`), its walls are the high cells; its
*rim height* is the most common height of those cells (a taller front panel or a lower
handle cover fewer cells than the walls); its *rim* is every point of the cells at or above
that height; the *opening* is the minimum-area rectangle of the rim, and the rim centre is
the opening's centre at rim height. The *floor* is the most common height of the low cells
inside the opening.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from common.contracts.errors import GroundingError
from common.lib.perception.heightmap import HeightMap, height_map
from common.lib.perception.pointcloud import ABOVE_SUPPORT_NOISE_M, ObjectCloud
from common.lib.perception.shapes import OrientedRect, fit_circle, min_area_rect
from services.grounding.objects import ObjectView
from services.grounding.parts import PartPoint

RIM_BIN_M = 0.004
RIM_SEARCH_FRACTION = 0.4
"""Wall tops are looked for above this fraction of the object's height."""
RIM_BELOW_M = 0.005
"""Upward points down to this far below the rim height still belong to the rim."""
MIN_RIM_CELLS = 6
MIN_OPENING_M = 0.03
"""A rim whose rectangle is narrower than this is one wall, not an opening (m)."""
MIN_FLOOR_CELLS = 4
HEIGHT_CELL_M = 0.005
FLOOR_NEIGHBOUR_CELLS = 2
"""Wall cells within this many cells of a visible floor cell bound the opening."""
ENCLOSED_DIRECTIONS = 8
"""A low cell is floor when walls (or what covers the container) stand in this many of the
eight compass directions from it (all of them), within the object's size: the table seen
beside a cup's handle, or the bottom of the handle, is low too, but open to one side."""
COVER_ABOVE_M = 0.01
NEVER_COVER = frozenset({"robot", "table"})
"""The arm hovering over a container does not cover its rim."""
RIM_FLOOR_FRACTION = 0.3
"""Cells inside the rim lower than this fraction of its depth below it are the floor."""
LIP_BAND_M = 0.015
LIP_BIN_M = 0.01
OPEN_SIDE_COVERAGE = 0.5
HANDLE_CLEARANCE_M = 0.004
MIN_HANDLE_POINTS = 10
HANDLE_PROTRUSION_M = 0.01
"""A round body's handle sticks out of it by more than this (m): room for a finger between
handle and body; the body's own wall, a few millimetres outside its rim's circle, does not."""
HANDLE_SECTOR_RAD = np.radians(60.0)
"""A round body's handle is the heaviest sector this wide (about the body's axis) of what
sticks out of it: a mug's handle spans 20–40°, and the body's own silhouette, cut from its
mask and lying just outside the rim's circle in the depth noise, spreads over half a turn."""
ROUND_RMS_FRACTION = 0.1
WALL_FIT_STEP_DEG = 1.0
WALL_FIT_GAIN = 2.0
"""A rectangle whose sides the rim's points lie this many times closer to than to the
minimum-area rectangle's replaces it (:func:`_wall_rect`)."""
WALL_FIT_MIN_M = 0.006
"""Rim points this close (mean, m) to the minimum-area rectangle's sides lie along them."""
STRAY_REACH_M = 0.05
"""Unlabelled points this close to a container's rim rectangle (m) may be its own: a mug's
handle sticks out of its body by up to 5 cm."""
STRAY_WINDOW_PX = 60
"""Unclaimed pixels are looked for this far around the container's mask (px): 5 cm at 0.45 m
from a 515 px focal length."""


def _codes(cells: np.ndarray) -> np.ndarray:
    return cells[:, 0] * 1_000_003 + cells[:, 1]


class _Occupied:
    """Which integer cells (N, 2) are in a set: a dense boolean grid over the bounding box of
    ``around`` widened by ``pad`` cells, so that a lookup of any cell of ``around`` moved by
    at most ``pad`` is one indexing (no hash per cell, no bounds check)."""

    def __init__(self, cells: np.ndarray, around: np.ndarray, pad: int) -> None:
        self.low = around.min(axis=0) - pad
        self.grid = np.zeros(tuple(around.max(axis=0) + pad - self.low + 1), dtype=bool)
        self.grid[tuple((cells - self.low).T)] = True

    def contains(self, cells: np.ndarray) -> np.ndarray:
        """(N,) True where a cell of ``cells`` (within the grid) is in the set."""
        at = cells - self.low
        return self.grid[at[:, 0], at[:, 1]]


def _lookup(hmap: HeightMap, cells: np.ndarray) -> np.ndarray:
    """The height map's top height at each of ``cells`` (−inf where it has none)."""
    codes = _codes(hmap.cells)
    order = np.argsort(codes)
    sorted_codes = codes[order]
    wanted = _codes(cells)
    at = np.clip(np.searchsorted(sorted_codes, wanted), 0, max(len(codes) - 1, 0))
    found = sorted_codes[at] == wanted if len(codes) else np.zeros(len(cells), dtype=bool)
    return np.where(found, hmap.top_z[order][at] if len(codes) else 0.0, -np.inf)


def _near(cells: np.ndarray, targets: np.ndarray, reach: int) -> np.ndarray:
    """Mask of ``cells`` with one of ``targets`` within ``reach`` cells (either axis)."""
    near = np.zeros(len(cells), dtype=bool)
    if len(targets) == 0 or len(cells) == 0:
        return near
    # a target beyond the cells' box widened by ``reach`` is near none of them: leave it out
    low, high = cells.min(axis=0) - reach, cells.max(axis=0) + reach
    targets = targets[np.all((targets >= low) & (targets <= high), axis=1)]
    occupied = _Occupied(targets, cells, reach)
    for dx in range(-reach, reach + 1):
        for dy in range(-reach, reach + 1):
            near |= occupied.contains(cells + np.array([dx, dy]))
    return near


def _enclosed(
    cells: np.ndarray, candidates: np.ndarray, walls: np.ndarray, reach: int
) -> np.ndarray:
    """Mask of the ``candidates`` cells with a ``walls`` cell in at least
    :data:`ENCLOSED_DIRECTIONS` of the eight compass directions within ``reach`` cells."""
    start = cells[candidates]
    if len(start) == 0:
        return np.zeros(len(cells), dtype=bool)
    occupied = _Occupied(cells[walls], cells, reach)
    hits = np.zeros(len(start), dtype=int)
    for direction in ((1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)):
        step = np.array(direction)
        hit = np.zeros(len(start), dtype=bool)
        for k in range(1, reach + 1):
            hit |= occupied.contains(start + k * step)
        hits += hit
    enclosed = np.zeros(len(cells), dtype=bool)
    enclosed[np.nonzero(candidates)[0][hits >= ENCLOSED_DIRECTIONS]] = True
    return enclosed


def _scene_height_map(view: ObjectView, label: str) -> HeightMap | None:
    """The height map of the object labelled ``label`` (None when it shows no points)."""

    def compute() -> HeightMap | None:
        try:
            return height_map(view.scene.object(label).points, HEIGHT_CELL_M)
        except GroundingError:
            return None

    return view.scene.memoised(("height_map", label, HEIGHT_CELL_M), compute)


def _top_walls(top_z: np.ndarray, high: np.ndarray) -> np.ndarray:
    """The high cells at or just below the highest height bin that holds a wall's worth of
    cells (:data:`MIN_RIM_CELLS`): with no floor in sight the rim is the top of the walls,
    and a handle's top below it (a cup's) must not outvote it."""
    bins = np.floor(top_z / RIM_BIN_M).astype(np.int64)
    labels, counts = np.unique(bins[high], return_counts=True)
    full = labels[counts >= MIN_RIM_CELLS]
    if len(full) == 0:
        return high
    return high & (bins >= full.max() - 1)


def _weighted_mode(values: np.ndarray, weights: np.ndarray, bin_m: float) -> float:
    """The weighted mean of the values in the heaviest ±1 bin around the heaviest bin."""
    bins = np.floor(values / bin_m).astype(int)
    labels, inverse = np.unique(bins, return_inverse=True)
    totals = np.bincount(inverse, weights=weights)
    best = labels[int(np.argmax(totals))]
    near = np.abs(bins - best) <= 1
    return float(np.average(values[near], weights=weights[near]))


@dataclass(frozen=True)
class Opening:
    """A container's rim: its height, points and the rectangle they span."""

    rim_z: float
    rim: np.ndarray  # mask over the object's points
    rect: OrientedRect


class Container:
    """Container geometry of one object view (computed on first use)."""

    def __init__(self, view: ObjectView) -> None:
        self.view = view

    @cached_property
    def heights(self) -> HeightMap:
        return height_map(self.view.points, HEIGHT_CELL_M)

    @cached_property
    def opening(self) -> Opening:
        view, hmap = self.view, self.heights
        bottom, top = view.extents.bottom_z, view.extents.top_z
        open_cells = ~self._covered(hmap.cells, hmap.top_z)
        high = open_cells & (hmap.top_z >= bottom + RIM_SEARCH_FRACTION * (top - bottom))
        if high.sum() < MIN_RIM_CELLS:
            raise GroundingError(
                f"{view.label!r} shows no rim: only {int(high.sum())} high cells seen from above",
                hint="is it a container? rim/inside/lip are parts of open containers",
            )
        low = open_cells & (hmap.top_z <= bottom + RIM_FLOOR_FRACTION * (top - bottom))
        reach = int(np.ceil(view.extents.length_m / HEIGHT_CELL_M))
        low = _enclosed(hmap.cells, low, high | ~open_cells, reach)
        # Only a floor seen over a few cells bounds the opening: one or two low cells (a
        # glimpse past contents that hide the floor, e.g. beads in a cup) may lie next to a
        # handle rather than the walls.
        beside_floor = high & _near(hmap.cells, hmap.cells[low], FLOOR_NEIGHBOUR_CELLS)
        enough = low.sum() >= MIN_FLOOR_CELLS and beside_floor.sum() >= MIN_RIM_CELLS
        walls = beside_floor if enough else _top_walls(hmap.top_z, high)
        cell_z = hmap.top_z[walls]
        rim_z = _weighted_mode(cell_z, np.ones(len(cell_z)), RIM_BIN_M)
        z = view.points[:, 2]
        keys = np.floor(view.points[:, :2] / HEIGHT_CELL_M).astype(np.int64)
        rim = (hmap.point_top() >= rim_z - RIM_BELOW_M) & (z >= rim_z - RIM_BELOW_M)
        high_point = hmap.point_top() >= bottom + RIM_SEARCH_FRACTION * (top - bottom)
        rim &= ~self._covered(keys, z)
        rect = min_area_rect(view.points[rim, :2])
        if rect is None:
            raise GroundingError(f"{view.label!r}: the rim points span no area")
        if 2 * float(rect.half.min()) < MIN_OPENING_M:
            # One wall taller than the others (a drawer's front panel, the rest of its walls
            # under the cabinet or too thin to see) is no opening: the opening is what of
            # the container's upper part is in the open — walls and the floor between.
            upper = high_point & ~self._covered(keys, z)
            wide = min_area_rect(view.points[upper, :2])
            if wide is not None and 2 * float(wide.half.min()) >= MIN_OPENING_M:
                return Opening(rim_z=rim_z, rim=rim, rect=wide)
        return Opening(rim_z=rim_z, rim=rim, rect=_wall_rect(view.points[rim, :2], rect))

    def _covered(self, cells: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Which (cell, height) pairs lie under another object (a cabinet's top over its
        drawer, a lid): the part of a rim under something is not part of the opening."""
        view = self.view
        covered = np.zeros(len(cells), dtype=bool)
        for other in sorted(set(view.scene.labels.values()) - {view.label, *NEVER_COVER}):
            other_map = _scene_height_map(view, other)
            if other_map is not None:
                above = _lookup(other_map, cells)
                covered |= above > z + COVER_ABOVE_M
        return covered

    @cached_property
    def floor_z(self) -> tuple[float, int]:
        """Height of the inside floor (m) and the number of floor cells seen."""
        view, opening, hmap = self.view, self.opening, self.heights
        inside = np.all(
            np.abs(opening.rect.local(hmap.cell_centers())) <= opening.rect.half - 0.005, axis=1
        )
        depth = opening.rim_z - view.extents.bottom_z
        low = inside & (hmap.top_z < opening.rim_z - RIM_FLOOR_FRACTION * depth)
        if low.sum() < MIN_FLOOR_CELLS:
            return view.extents.support_z, 0
        z = hmap.top_z[low]
        return _weighted_mode(z, np.ones(len(z)), RIM_BIN_M), int(low.sum())

    def rim_center(self) -> PartPoint:
        opening = self.opening
        c = opening.rect.center
        return PartPoint(
            np.array([c[0], c[1], opening.rim_z]),
            int(opening.rim.sum()),
            f"centre of the rim's rectangle {2 * opening.rect.half[0] * 100:.1f} × "
            f"{2 * opening.rect.half[1] * 100:.1f} cm at rim height {opening.rim_z:.3f} m",
        )

    def inside_center(self) -> PartPoint:
        c = self.opening.rect.center
        floor, n = self.floor_z
        note = "opening centre on the inside floor" if n else "opening centre at support height"
        return PartPoint(np.array([c[0], c[1], floor]), n, note)

    @cached_property
    def stray(self) -> ObjectCloud | None:
        """The points no detected object claims (:meth:`SceneCloud.unclaimed_near`) within
        :data:`STRAY_REACH_M` of the rim's rectangle, higher than
        :data:`ABOVE_SUPPORT_NOISE_M` over the container's support and no higher than its
        rim: parts the detector's mask left out (a mask eroded by a pixel or two loses a wall
        the camera sees one or two pixels wide, or a thin handle)."""
        view, opening = self.view, self.opening
        cloud = view.scene.unclaimed_near(view.label, STRAY_WINDOW_PX)
        if cloud is None:
            return None
        z = cloud.points[:, 2]
        local = np.abs(opening.rect.local(cloud.points[:, :2]))
        keep = (
            np.all(local <= opening.rect.half + STRAY_REACH_M, axis=1)
            & (z > view.extents.support_z + ABOVE_SUPPORT_NOISE_M)
            & (z <= opening.rim_z + RIM_BELOW_M)
        )
        return cloud.subset(keep)

    @cached_property
    def stray_rim(self) -> np.ndarray:
        """(N, 2) xy of the :attr:`stray` points at rim height within :data:`LIP_BAND_M`
        outside the opening: a wall the detector's mask left out."""
        stray, opening = self.stray, self.opening
        if stray is None:
            return np.zeros((0, 2))
        points = stray.points[stray.points[:, 2] >= opening.rim_z - RIM_BELOW_M]
        local = np.abs(opening.rect.local(points[:, :2]))
        near = np.all(local <= opening.rect.half + LIP_BAND_M, axis=1)
        return points[near, :2]

    def _side_coverage(self, k: int, sign: float) -> float:
        rect = self.opening.rect
        rim_xy = np.vstack([self.view.points[self.opening.rim, :2], self.stray_rim])
        local = rect.local(rim_xy)
        along = local[:, 1 - k]
        near = np.abs(local[:, k] - sign * rect.half[k]) <= LIP_BAND_M
        span = rect.half[1 - k] - LIP_BAND_M
        if span <= LIP_BIN_M:
            return 1.0
        edges = np.arange(-span, span + 1e-9, LIP_BIN_M)
        hit = np.histogram(along[near], bins=edges)[0] > 0
        return float(hit.mean()) if len(hit) else 1.0

    def lip_center(self) -> PartPoint:
        """The middle of the open side (the side without a wall), at floor height."""
        rect = self.opening.rect
        sides = [(k, s) for k in (0, 1) for s in (1.0, -1.0)]
        coverage = [self._side_coverage(k, s) for k, s in sides]
        best = int(np.argmin(coverage))
        if coverage[best] >= OPEN_SIDE_COVERAGE:
            raise GroundingError(
                f"{self.view.label!r} has no open side: every side of its rim is walled "
                f"(least covered side {coverage[best]:.0%})",
                hint="a lip is the open edge of a dustpan or scoop",
            )
        k, s = sides[best]
        xy = rect.center + s * rect.half[k] * rect.axes[k]
        floor, n = self.floor_z
        return PartPoint(
            np.array([xy[0], xy[1], floor]),
            n,
            f"middle of the open side of the rim (wall coverage {coverage[best]:.0%})",
        )

    def handle_center(self) -> PartPoint:
        """The centre of what sticks out of the body below the rim: a cup's handle, a
        drawer's. The body is the rim's circle when the rim is round (RMS off the circle
        under 10% of its radius), else the rim's rectangle. The :attr:`stray` points count
        too: an eroded mask loses a thin handle first."""
        view, opening = self.view, self.opening
        points, weights = view.points, view.cloud.weights
        if self.stray is not None:
            points = np.vstack([points, self.stray.points])
            weights = np.concatenate([weights, self.stray.weights])
        rim_xy = view.points[opening.rim, :2]
        circle = fit_circle(rim_xy)
        keys = np.floor(points[:, :2] / HEIGHT_CELL_M).astype(np.int64)
        candidates = (points[:, 2] < opening.rim_z - RIM_BELOW_M) & ~self._covered(
            keys, points[:, 2]
        )
        if circle is not None and _round(rim_xy, *circle):
            centre, radius = circle
            offset = points[:, :2] - centre
            protrusion = np.linalg.norm(offset, axis=1) - radius
            handle = candidates & (protrusion > HANDLE_CLEARANCE_M)
            handle &= _heaviest_sector(np.arctan2(offset[:, 1], offset[:, 0]), weights, handle)
            reaching = int((handle & (protrusion > HANDLE_PROTRUSION_M)).sum())
            body = f"round body r = {radius * 100:.1f} cm"
            detail = f", {reaching} of them by more than {HANDLE_PROTRUSION_M * 100:.0f} cm"
        else:
            local = np.abs(opening.rect.local(points[:, :2]))
            handle = candidates & np.any(local > opening.rect.half + HANDLE_CLEARANCE_M, axis=1)
            reaching = int(handle.sum())
            body, detail = "the rim's rectangle", ""
        if handle.sum() < MIN_HANDLE_POINTS or reaching < MIN_HANDLE_POINTS:
            raise GroundingError(
                f"no handle visible on {view.label!r}: {int(handle.sum())} points below its "
                f"rim stick out of its body ({body}){detail}"
            )
        unlabelled = int(handle[len(view.points) :].sum())
        point = np.average(points[handle], axis=0, weights=weights[handle])
        return PartPoint(
            point,
            int(handle.sum()),
            f"area-weighted centre of the points outside the {body}, below the rim"
            + (f" ({unlabelled} of them outside the detector's mask)" if unlabelled else ""),
        )


def _heaviest_sector(angles: np.ndarray, weights: np.ndarray, among: np.ndarray) -> np.ndarray:
    """Mask of the ``among`` points in the :data:`HANDLE_SECTOR_RAD` window of ``angles``
    (rad) that holds the most weight."""
    index = np.nonzero(among)[0]
    if len(index) == 0:
        return among
    order = index[np.argsort(angles[index])]
    a = np.concatenate([angles[order], angles[order] + 2 * np.pi])
    w = np.concatenate([weights[order], weights[order]])
    total = np.concatenate([[0.0], np.cumsum(w)])
    end = np.searchsorted(a, a[: len(order)] + HANDLE_SECTOR_RAD, side="right")
    start = int(np.argmax(total[end] - total[: len(order)]))
    picked = np.zeros(len(angles), dtype=bool)
    picked[np.concatenate([order, order])[start : end[start]]] = True
    return picked


def _side_distance(xy: np.ndarray, rect: OrientedRect) -> float:
    """Mean distance of points inside ``rect`` to its nearest side (m)."""
    local = np.abs(rect.local(xy))
    return float(np.mean(np.min(np.maximum(rect.half - local, 0.0), axis=1)))


def _wall_rect(xy: np.ndarray, rect: OrientedRect) -> OrientedRect:
    """The rectangle whose sides the rim's points ``xy`` lie along. With three or four walls
    seen that is the minimum-area rectangle ``rect``; with two neighbouring walls only (an L:
    the detector's mask eroded off a wall the camera sees one or two pixels wide) the
    minimum-area rectangle lies along the L's diagonal, the walls running through its inside,
    and the rectangle turned along the walls (the best of whole-degree turns, by
    :func:`_side_distance`) replaces it when the points lie :data:`WALL_FIT_GAIN` times
    closer to its sides."""
    base = _side_distance(xy, rect)
    if base <= WALL_FIT_MIN_M:
        return rect
    best, best_rect = base, rect
    for angle in np.radians(np.arange(0.0, 90.0, WALL_FIT_STEP_DEG)):
        e = np.array([np.cos(angle), np.sin(angle)])
        axes = np.array([e, [-e[1], e[0]]])
        local = xy @ axes.T
        lo, hi = local.min(axis=0), local.max(axis=0)
        candidate = OrientedRect(center=((lo + hi) / 2.0) @ axes, axes=axes, half=(hi - lo) / 2.0)
        distance = _side_distance(xy, candidate)
        if distance < best:
            best, best_rect = distance, candidate
    return best_rect if best * WALL_FIT_GAIN <= base else rect


def _round(xy: np.ndarray, centre: np.ndarray, radius: float) -> bool:
    residual = np.linalg.norm(xy - centre, axis=1) - radius
    return bool(np.sqrt(np.mean(residual**2)) <= ROUND_RMS_FRACTION * radius)
