"""The tool in hand: which segment the gripper holds, its frame and its working end.

One rule for the Vision Module and the heuristic agents, from what a real system sees: the
robot state says the gripper is closed on something (``holding``: closed, not shut, fingers
still) and where the TCP is; the view says which segment is at the fingers — the one with the
most visible points within :data:`HELD_DISTANCE_M` of the TCP. A held tool hangs along the
end-effector's approach axis (eef z), so its *working end* (sole, felt, edge, bristles) is
the far end of its points along eef z. Base frame, metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from common.contracts.errors import GroundingError
from common.contracts.observation import Observation
from common.lib.perception.pointcloud import ObjectCloud, SceneCloud


@dataclass(frozen=True)
class ToolFrame:
    """The end-effector frame at capture time (base frame): TCP position and x/y/z axes."""

    origin: np.ndarray  # (3,)
    rotation: np.ndarray  # (3, 3), columns eef x (orthogonal), y (pinch), z (approach)

    def local(self, points: np.ndarray) -> np.ndarray:
        """(N, 3) coordinates of base-frame points in the eef frame."""
        return (np.asarray(points, dtype=float) - self.origin) @ self.rotation

    def to_base(self, local: np.ndarray) -> np.ndarray:
        """A point given in the eef frame, in the base frame."""
        return self.origin + self.rotation @ np.asarray(local, dtype=float)

    @property
    def pinch_yaw(self) -> float:
        """Direction of the pinch axis (eef y) about world z from world x (rad)."""
        return float(np.arctan2(self.rotation[1, 1], self.rotation[0, 1]))


def tool_frame(observation: Observation) -> ToolFrame:
    """The eef frame from the observation's robot state (forward kinematics of the robot)."""
    matrix = observation.robot_state.tcp_pose.matrix()
    return ToolFrame(origin=matrix[:3, 3].copy(), rotation=matrix[:3, :3].copy())


HELD_DISTANCE_M = 0.04
"""A segment with visible points this close to the TCP is at the fingers."""
NEVER_HELD = frozenset({"robot", "table"})


def held_label(scene: SceneCloud) -> str | None:
    """The label of the object in the gripper at capture time, or None (see the module
    docstring). Computed once per scene."""
    return scene.memoised(("held_label",), lambda: _held_label(scene))


def _held_label(scene: SceneCloud) -> str | None:
    if not scene.observation.robot_state.holding:
        return None
    tcp = tool_frame(scene.observation).origin
    best, most = None, 0
    for label in sorted(set(scene.labels.values()) - NEVER_HELD):
        try:
            points = scene.object(label).points
        except GroundingError:
            continue
        near = int((np.linalg.norm(points - tcp, axis=1) <= HELD_DISTANCE_M).sum())
        if near > most:
            best, most = label, near
    return best


END_BAND_M, END_BAND_FRACTION = 0.01, 0.25
"""The working end: the points within 1 cm of the far end along eef z, or within a quarter
of the tool's length when that is less."""
END_PERCENTILE = 99.5
"""The far end is this percentile of the points' depths along eef z (robust to one pixel)."""
MIN_END_POINTS = 8


@dataclass(frozen=True)
class WorkingEnd:
    """The far end of a held tool along eef z: its points and the centre of its face."""

    band: np.ndarray  # (N,) bool over the tool's points: the end band
    local: np.ndarray  # (N, 3) the tool's points in the eef frame
    far_m: float  # depth of the far end along eef z from the TCP
    center: np.ndarray  # (3,) base frame: far end, middle of the band in eef x and y
    size_m: np.ndarray  # (2,) extent of the band in eef x and y


def working_end(cloud: ObjectCloud, frame: ToolFrame, part: str = "working end") -> WorkingEnd:
    """The working end of the tool whose visible points are ``cloud``; ``part`` names it in
    errors. The face's centre across the tool is the middle of the extent, in eef x and y, of
    the points in the end band (the camera sees two adjacent sides of the tool, which together
    span both directions)."""
    local = frame.local(cloud.points)
    depth = local[:, 2]
    far = float(np.percentile(depth, END_PERCENTILE))
    length = far - float(np.percentile(depth, 100.0 - END_PERCENTILE))
    band = depth >= far - min(END_BAND_M, END_BAND_FRACTION * max(length, 1e-3))
    if band.sum() < MIN_END_POINTS:
        raise GroundingError(
            f"the {part} of {cloud.label!r} shows only {int(band.sum())} points at its far end"
        )
    lo = np.percentile(local[band, :2], 1, axis=0)
    hi = np.percentile(local[band, :2], 99, axis=0)
    center = frame.to_base(np.array([*(lo + hi) / 2.0, far]))
    return WorkingEnd(band=band, local=local, far_m=far, center=center, size_m=hi - lo)
