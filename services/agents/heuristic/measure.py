"""What the heuristic agents measure in the observation: sizes, heights, orientations.

Everything comes from the RGB-D observation alone (depth back-projected with the calibrated
camera, the segmentation and its labels, the robot state at capture time) — never from the
simulator. Positions are metres in the robot base frame (z up, table top z = 0); angles are
radians about world z, measured from world x (counter-clockwise seen from above).

A single view sees only the camera's side of an object, so the figures are robust estimates:
percentiles instead of extremes, footprints from the visible points projected on the table.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from common.contracts.errors import GroundingError
from common.contracts.observation import Observation
from common.lib.perception.pointcloud import ObjectCloud, SceneCloud

TOP_PERCENTILE = 98.0
"""The top of an object is this percentile of its points' heights (robust to stray pixels)."""

EDGE_PERCENTILE = 2.0
"""Footprint bounds use this percentile and its complement."""

RING_INNER_M, RING_OUTER_M = 0.006, 0.025
"""The support under an object is sampled in this ring around its footprint (m)."""

IN_HAND_RADIUS_M = 0.16
"""An object whose points lie this close to the TCP at capture time is in the gripper (m)."""

PAD_HALF_M = (0.012, 0.016)
"""Half size of the area a finger pad sweeps when it comes down (along, across the pinch; m),
a little larger than the pad itself."""

ANGLE_STEPS = 180
"""Directions tried when searching a footprint's narrowest width (1° apart)."""


@dataclass(frozen=True)
class ObjectSize:
    """The measured size of one labelled object (m, base frame).

    ``centre`` is the footprint centre (x, y) with the mid height; ``top_z`` and ``support_z``
    the heights of its top and of the surface around it; ``bottom_z`` its lowest visible
    part, never below the support (an object may rest on something higher, a handset on its
    cradle); ``width_m``/``length_m`` the
    narrowest and widest horizontal extents; ``width_yaw`` the direction (rad about world z)
    across which the footprint is narrowest — the way a parallel gripper should pinch it.
    """

    label: str
    centre: np.ndarray
    top_z: float
    support_z: float
    bottom_z: float
    width_m: float
    length_m: float
    width_yaw: float
    n_points: int

    @property
    def height_m(self) -> float:
        """Height above its support (m)."""
        return max(self.top_z - self.support_z, 0.0)

    @property
    def mid_z(self) -> float:
        """Half-way between bottom and top (m): where a body-centre keypoint lies."""
        return 0.5 * (self.top_z + self.bottom_z)


MAX_FOOTPRINT_POINTS = 3000
"""Footprint searches use at most this many points (an even subsample)."""


def _narrowest_direction(xy: np.ndarray) -> tuple[float, float, float]:
    """(yaw, narrowest width, widest width) of a 2-D point set, by a 1° caliper search."""
    if len(xy) > MAX_FOOTPRINT_POINTS:
        xy = xy[:: len(xy) // MAX_FOOTPRINT_POINTS + 1]
    centred = xy - xy.mean(axis=0)
    angles = np.linspace(0.0, np.pi, ANGLE_STEPS, endpoint=False)
    directions = np.column_stack([np.cos(angles), np.sin(angles)])
    projections = centred @ directions.T
    low = np.percentile(projections, EDGE_PERCENTILE, axis=0)
    high = np.percentile(projections, 100.0 - EDGE_PERCENTILE, axis=0)
    widths = high - low
    best = int(np.argmin(widths))
    return float(angles[best]), float(widths[best]), float(widths.max())


STANDING_GAP_FRACTION = 0.3
"""A lowest visible point less than this fraction of the height above the support: the
object stands on the support (its underside is just hidden)."""
ROUND_FOOTPRINT = 0.8
"""A footprint this round (narrow/wide) whose bottom is hidden is a round body resting on
the support (the camera sees only its upper half)."""


def _standing_bottom(support: float, lowest: float, top: float, roundness: float) -> float:
    """Where an object's underside is (m): on the support, unless its lowest visible point
    stands clearly above it on an elongated object (a handset on its cradle)."""
    gap = lowest - support
    if gap <= STANDING_GAP_FRACTION * max(top - support, 1e-3) or roundness >= ROUND_FOOTPRINT:
        return support
    return lowest


class SceneMeasure:
    """Measurements of one observation, computed lazily and kept for its lifetime."""

    def __init__(self, observation: Observation) -> None:
        self.observation = observation
        self.cloud = SceneCloud(observation)
        self._sizes: dict[str, ObjectSize] = {}

    @cached_property
    def labels(self) -> tuple[str, ...]:
        """The distinct visible labels, sorted."""
        return tuple(sorted(set(self.observation.labels.values())))

    @property
    def tcp_position(self) -> np.ndarray:
        """The TCP at capture time (m, base frame)."""
        return np.array(self.observation.robot_state.tcp_pose.position, dtype=float)

    @property
    def pinch_yaw(self) -> float:
        """Direction of the gripper's pinch axis (eef y) about world z at capture (rad)."""
        rotation = self.observation.robot_state.tcp_pose.rotation()
        return float(np.arctan2(rotation[1, 1], rotation[0, 1]))

    def points(self, label: str) -> ObjectCloud:
        """The visible points of ``label`` (GroundingError naming visible labels if absent)."""
        return self.cloud.object(label)

    def size(self, label: str) -> ObjectSize:
        """The :class:`ObjectSize` of ``label``."""
        if label not in self._sizes:
            self._sizes[label] = self._measure(label)
        return self._sizes[label]

    def width_along(self, label: str, yaw: float) -> float:
        """Extent of ``label``'s footprint along the direction ``yaw`` (m, robust)."""
        xy = self.points(label).points[:, :2]
        projection = xy @ np.array([np.cos(yaw), np.sin(yaw)])
        low, high = np.percentile(projection, [EDGE_PERCENTILE, 100.0 - EDGE_PERCENTILE])
        return float(high - low)

    def _measure(self, label: str) -> ObjectSize:
        obj = self.points(label)
        points = obj.points
        top = float(np.percentile(points[:, 2], TOP_PERCENTILE))
        xy = points[:, :2]
        low = np.percentile(xy, EDGE_PERCENTILE, axis=0)
        high = np.percentile(xy, 100.0 - EDGE_PERCENTILE, axis=0)
        yaw, width, length = _narrowest_direction(xy)
        support = self._support_z(label, low, high, top)
        bottom = _standing_bottom(
            support, float(np.percentile(points[:, 2], EDGE_PERCENTILE)), top, width / length
        )
        centre_xy = 0.5 * (low + high)
        return ObjectSize(
            label=label,
            centre=np.array([centre_xy[0], centre_xy[1], 0.5 * (top + bottom)]),
            top_z=top,
            support_z=support,
            bottom_z=bottom,
            width_m=width,
            length_m=length,
            width_yaw=yaw,
            n_points=len(points),
        )

    @cached_property
    def _surfaces(self) -> tuple[np.ndarray, np.ndarray]:
        """Every valid point not on the robot (N×3, m) and its segment id (N,)."""
        points = self.cloud.points
        mask = np.isfinite(points[..., 2])
        robot_ids = self.cloud.segment_ids("robot")
        if robot_ids:
            mask &= ~np.isin(self.observation.segmentation, robot_ids)
        return points[mask], self.observation.segmentation[mask]

    def _support_z(self, label: str, low: np.ndarray, high: np.ndarray, top: float) -> float:
        """Median height of other surfaces in a ring just outside the footprint (m)."""
        points, segments = self._surfaces
        outer_lo, outer_hi = low - RING_OUTER_M, high + RING_OUTER_M
        box = np.all((points[:, :2] >= outer_lo) & (points[:, :2] <= outer_hi), axis=1)
        box &= ~np.isin(segments, self.cloud.segment_ids(label))
        candidates = points[box]
        inner_lo, inner_hi = low - RING_INNER_M, high + RING_INNER_M
        xy = candidates[:, :2]
        in_outer = np.all((xy >= outer_lo) & (xy <= outer_hi), axis=1)
        in_inner = np.all((xy >= inner_lo) & (xy <= inner_hi), axis=1)
        ring = candidates[in_outer & ~in_inner & (candidates[:, 2] < top)]
        if len(ring) < 10:
            return 0.0
        return max(float(np.median(ring[:, 2])), 0.0)

    def in_hand(self) -> str | None:
        """The label of an object held by the gripper at capture (a tool in hand), or None.

        An object counts as held when the robot reports ``holding`` and most of the object's
        points lie within :data:`IN_HAND_RADIUS_M` of the TCP.
        """
        if not self.observation.robot_state.holding:
            return None
        best, best_fraction = None, 0.5
        for label in self.labels:
            if label in ("robot", "table"):
                continue
            try:
                points = self.points(label).points
            except GroundingError:
                continue
            near = np.linalg.norm(points - self.tcp_position, axis=1) < IN_HAND_RADIUS_M
            fraction = float(near.mean())
            if fraction > best_fraction:
                best, best_fraction = label, fraction
        return best

    def obstacle_height(
        self,
        label: str,
        centre_xy: np.ndarray,
        direction_yaw: float,
        offsets_m: tuple[float, ...],
        ignore: tuple[str, ...] = (),
    ) -> float:
        """Highest point of anything but ``label``, ``ignore``, table and robot under finger
        pads (m).

        The pads are :data:`PAD_HALF_M` rectangles centred ``offsets_m`` from ``centre_xy``
        along the direction ``direction_yaw`` (rad about world z); 0 when nothing is there.
        """
        points, segments = self._surfaces
        names = (label, *ignore, "table")
        ids = [sid for name in names for sid in self.cloud.segment_ids(name)]
        others = points[~np.isin(segments, ids)]
        if len(others) == 0:
            return 0.0
        along = np.array([np.cos(direction_yaw), np.sin(direction_yaw)])
        across = np.array([-along[1], along[0]])
        relative = others[:, :2] - centre_xy
        a, c = relative @ along, relative @ across
        highest = 0.0
        for offset in offsets_m:
            under = (np.abs(a - offset) <= PAD_HALF_M[0]) & (np.abs(c) <= PAD_HALF_M[1])
            if under.any():
                highest = max(highest, float(others[under, 2].max()))
        return highest

    def distance_xy(self, a: str, b: str) -> float:
        """Horizontal distance between the footprint centres of two objects (m)."""
        return float(np.linalg.norm(self.size(a).centre[:2] - self.size(b).centre[:2]))


def pinch_angle(width_yaw: float, current_yaw: float) -> float:
    """The pinch direction (rad about world z) across ``width_yaw`` nearest ``current_yaw``.

    A parallel gripper pinches along ±d alike, so of the two angles ``width_yaw`` and
    ``width_yaw + π`` the one needing the smaller turn from ``current_yaw`` is returned,
    expressed within ±π of ``current_yaw``.
    """
    options = [width_yaw + k * np.pi for k in range(-3, 4)]
    return float(min(options, key=lambda a: abs(a - current_yaw)))
