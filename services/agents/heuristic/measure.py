"""What the heuristic agents measure in the observation: sizes, heights, orientations.

Everything comes from the RGB-D observation alone (depth back-projected with the calibrated
camera, the segmentation and its labels, the robot state at capture time) — never from the
simulator. Positions are metres in the robot base frame (z up); angles are radians about
world z, measured from world x (counter-clockwise seen from above).

Object sizes are the perception library's (:func:`common.lib.perception.extents.
object_extents`, the measurer the Vision Module uses too), and so is the tool in hand
(:func:`common.lib.perception.held.held_label`): given the run's ``scene_facts`` artifact,
both are read from it, so the rules work from the measurements a language model is shown.
What is the agents' own is the question a grasp asks of the scene: what stands under the
open fingers.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from common.contracts.errors import GroundingError
from common.contracts.observation import Observation
from common.contracts.scene import MeasuredScene
from common.lib.perception.burst import MASK_SLACK_PX
from common.lib.perception.extents import ObjectExtents, extent_along, object_extents
from common.lib.perception.held import held_label, tool_frame, working_end
from common.lib.perception.pointcloud import ABOVE_SUPPORT_NOISE_M, ObjectCloud, SceneCloud
from common.lib.perception.scene_measure import extents_of

PAD_HALF_M = (0.012, 0.016)
"""Half size of the area a finger pad sweeps when it comes down (along, across the pinch; m),
a little larger than the pad itself."""
MIN_ABOVE_POINTS = 20
"""Fewer points than this above the support: a flat object, measured from all its points."""
NEAR_RADIUS_M = 0.2
"""Obstacle points this close to a grasp's centre (horizontally, m) are kept for its pads;
pads reaching further (beyond :data:`NEAR_RADIUS_M` − :data:`NEAR_MARGIN_M`) test them all."""
NEAR_MARGIN_M = 0.01
PALM_HALF_M = (0.059, 0.034)
"""Half size of the palm seen from above (along, across the pinch; m), with margin."""


class SceneMeasure:
    """Measurements of one observation, computed lazily and kept for its lifetime.

    ``cloud`` is the observation's back-projection when the caller has it already (the
    agents service shares one per observation among its roles; its memo keeps what they
    derive from it); ``facts`` the Vision Module's measurements of it, when the run has them
    (objects they do not cover, the table, are measured here)."""

    def __init__(
        self,
        observation: Observation,
        cloud: SceneCloud | None = None,
        facts: MeasuredScene | None = None,
    ) -> None:
        self.observation = observation
        self.cloud = cloud if cloud is not None else SceneCloud(observation)
        self.facts = facts
        self._extents: dict[str, ObjectExtents] = {}

    @cached_property
    def labels(self) -> tuple[str, ...]:
        """The distinct visible labels, sorted."""
        return tuple(sorted(set(self.observation.labels.values())))

    @property
    def pinch_yaw(self) -> float:
        """Direction of the gripper's pinch axis (eef y) about world z at capture (rad)."""
        return tool_frame(self.observation).pinch_yaw

    def points(self, label: str) -> ObjectCloud:
        """The visible points of ``label`` (GroundingError naming visible labels if absent)."""
        return self.cloud.object(label)

    def size(self, label: str) -> ObjectExtents:
        """The extents of ``label`` (top, support, underside, footprint, widths, centre)."""
        if label in self._extents:
            return self._extents[label]
        measured = self.facts.object(label) if self.facts is not None else None
        if measured is not None:
            extents = extents_of(measured)
        elif self.facts is not None and label in self.facts.unmeasured:
            raise GroundingError(self.facts.unmeasured[label])
        else:
            extents = object_extents(self.cloud, label)
        self._extents[label] = extents
        return extents

    def size_if_seen(self, label: str) -> ObjectExtents | None:
        """The extents of ``label``, or None if it is not visible enough to measure."""
        try:
            return self.size(label)
        except GroundingError:
            return None

    def width_along(self, label: str, yaw: float) -> float:
        """Extent of ``label``'s visible points along the direction ``yaw`` (m) — of those
        above the surface it stands on (:data:`ABOVE_SUPPORT_NOISE_M`) when there are any:
        the fingers close above it, and a detector's mask spilt onto it takes table points
        that are not the object's."""
        cloud = self.points(label)
        above = cloud.points[:, 2] > self.size(label).support_z + ABOVE_SUPPORT_NOISE_M
        if above.sum() >= MIN_ABOVE_POINTS:
            cloud = cloud.subset(above)
        return extent_along(cloud, yaw)

    @property
    def gripper_opening_m(self) -> float:
        """How far apart the fingers are at capture (m): the widest grasp, when it is open."""
        return float(self.observation.robot_state.gripper_width_m)

    def working_face(self, tool: str) -> np.ndarray | None:
        """Extent (m) of the held ``tool``'s working face along eef x and y
        (:func:`common.lib.perception.held.working_end`), or None where it cannot be read."""

        def measure() -> np.ndarray | None:
            observation = self.observation
            try:
                end = working_end(
                    self.points(tool), tool_frame(observation), observation=observation
                )
            except GroundingError:
                return None
            return None if end is None else np.asarray(end.size_m, dtype=float)

        return self.cloud.memoised(("working_face", tool), measure)

    def in_hand(self) -> str | None:
        """The label of the object held by the gripper at capture (a tool in hand), or None."""
        if self.facts is not None:
            return self.facts.held
        return held_label(self.cloud)

    @cached_property
    def _valid(self) -> np.ndarray:
        """(H, W) pixels with a point that is not on the robot."""
        valid = np.isfinite(self.cloud.points[..., 2])
        robot_ids = self.cloud.segment_ids("robot")
        if robot_ids:
            valid &= ~np.isin(self.observation.segmentation, robot_ids)
        return valid

    @cached_property
    def _surfaces(self) -> tuple[np.ndarray, np.ndarray]:
        """Every valid point not on the robot (N×3, m) and its segment id (N,)."""
        return self.cloud.points[self._valid], self.observation.segmentation[self._valid]

    def _rim(self, label: str) -> np.ndarray:
        """(N,) over :attr:`_surfaces`: the unclaimed pixels just outside ``label``'s mask,
        the object's own surface that an eroded detector mask left out."""
        return self.cloud.unclaimed_mask(label, MASK_SLACK_PX)[self._valid]

    def _others(self, label: str, ignore: tuple[str, ...]) -> np.ndarray:
        """The surface points (N×3, m) of anything but ``label`` (and its rim), ``ignore``,
        table and robot; kept per (label, ignore): a grasp tries many pads over the same."""

        def compute() -> np.ndarray:
            points, segments = self._surfaces
            names = (label, *ignore, "table")
            ids = [sid for name in names for sid in self.cloud.segment_ids(name)]
            return points[~np.isin(segments, ids) & ~self._rim(label)]

        return self.cloud.memoised(("obstacle_points", label, tuple(ignore)), compute)

    def _others_near(
        self, label: str, ignore: tuple[str, ...], centre_xy: np.ndarray, reach_m: float
    ) -> np.ndarray:
        """:meth:`_others` within ``reach_m`` of ``centre_xy`` (horizontally): the points
        within :data:`NEAR_RADIUS_M` are kept per centre, so the yaws and pads tried around
        one grasp test a few thousand points instead of the whole scene."""
        others = self._others(label, ignore)
        if reach_m > NEAR_RADIUS_M - NEAR_MARGIN_M:
            return others

        def compute() -> np.ndarray:
            offset = others[:, :2] - centre_xy
            return others[np.hypot(offset[:, 0], offset[:, 1]) <= NEAR_RADIUS_M]

        key = ("obstacle_points_near", label, tuple(ignore), tuple(map(float, centre_xy)))
        return self.cloud.memoised(key, compute)

    def obstacle_height(
        self,
        label: str,
        centre_xy: np.ndarray,
        direction_yaw: float,
        offsets_m: tuple[float, ...],
        ignore: tuple[str, ...] = (),
        *,
        half_m: tuple[float, float] = PAD_HALF_M,
    ) -> float:
        """Highest point of anything but ``label``, ``ignore``, table and robot under finger
        pads (m).

        The pads are ``half_m`` rectangles (along, across; default :data:`PAD_HALF_M`)
        centred ``offsets_m`` from ``centre_xy`` along the direction ``direction_yaw`` (rad
        about world z); 0 when nothing is there.
        """
        reach = max(abs(o) for o in offsets_m) + float(np.hypot(*half_m))
        others = self._others_near(label, ignore, centre_xy, reach)
        if len(others) == 0:
            return 0.0
        along = np.array([np.cos(direction_yaw), np.sin(direction_yaw)])
        across = np.array([-along[1], along[0]])
        relative = others[:, :2] - centre_xy
        a, c = relative @ along, relative @ across
        highest = 0.0
        for offset in offsets_m:
            under = (np.abs(a - offset) <= half_m[0]) & (np.abs(c) <= half_m[1])
            if under.any():
                highest = max(highest, float(others[under, 2].max()))
        return highest

    def distance_xy(self, a: str, b: str) -> float:
        """Horizontal distance between the footprint centres of two objects (m)."""
        return float(np.linalg.norm(self.size(a).footprint_center - self.size(b).footprint_center))


def pinch_angle(width_yaw: float, current_yaw: float) -> float:
    """The pinch direction (rad about world z) across ``width_yaw`` nearest ``current_yaw``.

    A parallel gripper pinches along ±d alike, so of the two angles ``width_yaw`` and
    ``width_yaw + π`` the one needing the smaller turn from ``current_yaw`` is returned,
    expressed within ±π of ``current_yaw``.
    """
    options = [width_yaw + k * np.pi for k in range(-3, 4)]
    return float(min(options, key=lambda a: abs(a - current_yaw)))
