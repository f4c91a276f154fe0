"""The tool in hand: which segment the gripper holds, its frame and its working end.

One rule for the Vision Module and the heuristic agents, from what a real system sees: the
robot state says the gripper is closed on something (``holding``: closed, not shut, fingers
still) and where the TCP is; the view says which segment is at the fingers — the one with the
most visible points within :data:`HELD_DISTANCE_M` of the TCP. A held tool hangs along the
end-effector's approach axis (eef z), so its *working end* (sole, felt, edge, bristles) is
the far end of its points along eef z. Base frame, metres.

Only the points joined to the fingers count as the tool: a real detector's mask spills over
the tool's outline onto the background behind it (a dilated mask) and the depth camera puts
flying pixels between the tool's edge and what lies behind it, metres away from the TCP.
:func:`attached` keeps the points linked to the ones at the fingers through gaps no larger
than :data:`LINK_M` (holes in the depth bridge; points beyond a depth jump do not).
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


LINK_M = 0.01
"""Voxel size of the attachment test: points in touching voxels (26-neighbours) are linked,
so gaps below 1–2 cm (depth holes, a thin handle seen edge-on) do not split the tool."""


def attached(points: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """(N,) bool: the points linked to those within :data:`HELD_DISTANCE_M` of ``origin``
    (the TCP) through voxels of :data:`LINK_M` that touch; all False when none is that close.
    """
    points = np.asarray(points, dtype=float)
    keep = np.zeros(len(points), dtype=bool)
    seeds = np.linalg.norm(points - origin, axis=1) <= HELD_DISTANCE_M
    if not seeds.any():
        return keep
    cells = np.floor(points / LINK_M).astype(np.int64)
    unique, inverse = np.unique(cells, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    index = {tuple(cell): i for i, cell in enumerate(unique.tolist())}
    reached = np.zeros(len(unique), dtype=bool)
    frontier = list(set(inverse[seeds].tolist()))
    reached[frontier] = True
    steps = [(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1)]
    while frontier:
        grown = []
        for i in frontier:
            x, y, z = unique[i]
            for a, b, c in steps:
                j = index.get((x + a, y + b, z + c))
                if j is not None and not reached[j]:
                    reached[j] = True
                    grown.append(j)
        frontier = grown
    return reached[inverse]


END_BAND_M, END_BAND_FRACTION = 0.01, 0.25
"""The working end: the points within 1 cm of the far end along eef z, or within a quarter
of the tool's length when that is less."""
END_PERCENTILE = 99.5
"""The far end is this percentile of the points' depths along eef z (robust to one pixel)."""
MIN_END_POINTS = 8


@dataclass(frozen=True)
class WorkingEnd:
    """The far end of a held tool along eef z: its points and the centre of its face."""

    band: np.ndarray  # (N,) bool over the tool's points: the end band (attached points only)
    local: np.ndarray  # (N, 3) the tool's points in the eef frame
    far_m: float  # depth of the far end along eef z from the TCP
    center: np.ndarray  # (3,) base frame: far end, middle of the lower quarter in eef x, y
    size_m: np.ndarray  # (2,) extent in eef x and y of the tool's lower quarter


def working_end(cloud: ObjectCloud, frame: ToolFrame, part: str = "working end") -> WorkingEnd:
    """The working end of the tool whose visible points are ``cloud``; ``part`` names it in
    errors. The face's centre across the tool is the middle of the extent, in eef x and y, of
    the points in the lower quarter of the tool (at least the end band): the camera sees two
    adjacent sides of the tool, which together span both directions, and a side whose lowest
    centimetre is lost to depth holes or an eroded mask still shows above it. Only the points
    :func:`attached` to the fingers count."""
    local = frame.local(cloud.points)
    tool = attached(cloud.points, frame.origin)
    if tool.sum() < MIN_END_POINTS:
        raise GroundingError(
            f"the {part} of {cloud.label!r} cannot be measured: only {int(tool.sum())} of its "
            f"{len(cloud)} visible points are at the fingers or joined to them",
            hint="the tool in hand must be visible below the gripper",
        )
    depth = local[tool, 2]
    far = float(np.percentile(depth, END_PERCENTILE))
    length = far - float(np.percentile(depth, 100.0 - END_PERCENTILE))
    band = tool & (local[:, 2] >= far - min(END_BAND_M, END_BAND_FRACTION * max(length, 1e-3)))
    if band.sum() < MIN_END_POINTS:
        raise GroundingError(
            f"the {part} of {cloud.label!r} shows only {int(band.sum())} points at its far end"
        )
    across = tool & (local[:, 2] >= far - max(END_BAND_M, END_BAND_FRACTION * length))
    lo = np.percentile(local[across, :2], 1, axis=0)
    hi = np.percentile(local[across, :2], 99, axis=0)
    center = frame.to_base(np.array([*(lo + hi) / 2.0, far]))
    return WorkingEnd(band=band, local=local, far_m=far, center=center, size_m=hi - lo)
