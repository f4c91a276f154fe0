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
from common.lib.perception.masks import dilate
from common.lib.perception.pointcloud import (
    EDGE_BAND_PX,
    ObjectCloud,
    SceneCloud,
    pixel_rays,
    project,
    to_base,
)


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
    ranged: np.ndarray  # (M, 3) base frame: a flat tool's end pixels without depth, on its plane


def working_end(
    cloud: ObjectCloud,
    frame: ToolFrame,
    part: str = "working end",
    observation: Observation | None = None,
) -> WorkingEnd:
    """The working end of the tool whose visible points are ``cloud``; ``part`` names it in
    errors. The face's centre across the tool is the middle of the extent, in eef x and y, of
    the points in the lower quarter of the tool (at least the end band): the camera sees two
    adjacent sides of the tool, which together span both directions, and a side whose lowest
    centimetre is lost to depth holes or an eroded mask still shows above it. Only the points
    :func:`attached` to the fingers count.

    With the ``observation`` the points came from, the view is asked where the tool really
    ends. Along its length (eef z) the face goes on as far as the depth image still shows
    the tool's surface past its lowest points (:func:`further_seen`). Across it, an end of
    the seen extent that the view does not show ending while the other end is seen ending
    (the far end of a long dark brush loses its depth returns; see :func:`hidden_ends`) is not
    trusted: the tool hangs from the gripper's axis, so that end reaches at least as far out
    as the mirror image of the seen end about the axis, and the face's centre across the
    tool comes from the robot's TCP frame rather than from the part of the tool in view. A
    flat tool (a blade, :data:`FLAT_TOOL_M`) whose mask returns no depth over much of it is
    measured with those pixels placed on the plane it is pinched in (:func:`on_pinch_plane`)."""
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
    plane = np.zeros((0, 3))
    if observation is not None:
        # the tool's mask without depth returns, less the EDGE_BAND_PX a mask may reach past
        # the tool: where the detector sees the tool and the depth does not answer
        ids = [sid for sid, name in observation.labels.items() if name == cloud.label]
        inner = ~dilate(~np.isin(observation.segmentation, ids), EDGE_BAND_PX)
        inner &= observation.depth_m <= 0
        far += further_seen(observation, frame, local[band], far, inner)
        # a flat tool's, on the plane it is pinched in
        flat = hi[1] - lo[1] <= FLAT_TOOL_M
        plane = on_pinch_plane(observation, frame, inner) if flat else np.zeros((0, 3))
        if len(plane) >= MIN_END_POINTS:
            far = max(far, float(np.percentile(plane[:, 2], END_PERCENTILE)))
            lower = plane[plane[:, 2] >= far - max(END_BAND_M, END_BAND_FRACTION * length)]
            if len(lower) >= MIN_END_POINTS:
                lo[0] = min(lo[0], float(np.percentile(lower[:, 0], 1)))
                hi[0] = max(hi[0], float(np.percentile(lower[:, 0], 99)))
        low_hidden, high_hidden = hidden_ends(observation, frame, local[across], (lo, hi), inner)
        lo, hi = (
            np.where(low_hidden, np.minimum(lo, -hi), lo),
            np.where(high_hidden, np.maximum(hi, -lo), hi),
        )
    center = frame.to_base(np.array([*(lo + hi) / 2.0, far]))
    ranged = plane[plane[:, 2] >= far - min(END_BAND_M, END_BAND_FRACTION * max(length, 1e-3))]
    return WorkingEnd(
        band=band,
        local=local,
        far_m=far,
        center=center,
        size_m=hi - lo,
        ranged=frame.origin + ranged @ frame.rotation.T,
    )


FLAT_TOOL_M = 0.025
"""A tool whose lower part spans less than this across the pinch (eef y, m) is flat: a blade,
lying in the plane across the pinch axis (the depth noise of an oblique view makes a 2 mm
blade's few points span up to 2 cm; a brush or an eraser block is 3 cm thick or more)."""
PLANE_REACH_M = 0.25
"""Pixels on the pinch plane farther than this from the TCP are not the tool's (m)."""


def on_pinch_plane(observation: Observation, frame: ToolFrame, pixels: np.ndarray) -> np.ndarray:
    """(N, 3) eef-frame points where the rays of ``pixels`` (H, W bool) meet the plane across
    the pinch axis (eef y) through the TCP, within :data:`PLANE_REACH_M` of the TCP and below
    it along eef z: a flat tool held between the fingers (a blade, :data:`FLAT_TOOL_M`) lies
    in that plane, so the pixels of its mask that return no depth (a thin, shiny blade seen
    edge-on) are placed there."""
    vv, uu = np.nonzero(pixels)
    if len(vv) == 0:
        return np.zeros((0, 3))
    camera = np.asarray(observation.camera_pose.position, dtype=float)
    rays = to_base(observation, pixel_rays(observation)[vv, uu]) - camera
    normal = frame.rotation[:, 1]
    facing = rays @ normal
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((frame.origin - camera) @ normal) / facing
    ok = np.isfinite(t) & (t > 0) & (np.abs(facing) > 1e-6 * np.linalg.norm(rays, axis=1))
    local = frame.local(camera + t[ok, None] * rays[ok])
    near = (np.linalg.norm(local, axis=1) <= PLANE_REACH_M) & (local[:, 2] > 0)
    return local[near]


PROBE_STEPS_M = (0.006, 0.012, 0.018)
"""Where the view is asked whether the tool goes on: this far past a seen end of it."""
PAST_MARGIN_M = 0.01
"""A probe is seen past when the view's depth there lies this much beyond it."""
END_EDGE_M = 0.004
"""The points of a seen end: within this of the extent's bound across the tool."""


def hidden_ends(
    observation: Observation,
    frame: ToolFrame,
    local: np.ndarray,
    bounds: tuple[np.ndarray, np.ndarray],
    mask: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(2,) bool each: whether the low and the high end, in eef x and y, of the tool's points
    ``local`` (eef frame; visible extent ``bounds``) are hidden while the other end is seen.

    Each end's points are moved a little further out along the axis (:data:`PROBE_STEPS_M`)
    and projected into the view. Where the view's depth lies beyond the moved point by
    :data:`PAST_MARGIN_M` (the table behind the tool), the tool is seen to end; where it is
    the moved point's depth or nearer (the tool's own surface going on, its points dropped by
    the filters: a dark face's returns are sparse and lone returns count as flying pixels; or
    the gripper in front of it), the tool may go on. An end is hidden when most of its
    answered probes say it may go on and the other end is seen ending (when neither end is
    seen ending the view says nothing about either). As in :func:`further_seen`, a probe on a
    pixel of the tool's ``mask`` without a depth return says the tool may go on."""
    ends_seen = np.zeros((2, 2), dtype=bool)
    goes_on = np.zeros((2, 2), dtype=bool)
    for axis in (0, 1):
        for side, bound in enumerate((bounds[0][axis], bounds[1][axis])):
            sign = 1.0 if side else -1.0
            ends = local[np.abs(local[:, axis] - bound) <= END_EDGE_M]
            if len(ends) == 0:
                continue
            probes = []
            for step in PROBE_STEPS_M:
                moved = ends.copy()
                moved[:, axis] = bound + sign * step
                probes.append(moved)
            on, past = _probe_votes(observation, frame, np.vstack(probes), mask)
            ends_seen[side, axis] = past > on
            goes_on[side, axis] = on > past
    hidden = goes_on & ends_seen[::-1]
    return hidden[0], hidden[1]


FURTHER_STEPS_M = tuple(0.002 * k for k in range(1, 31))
"""How far past the far end of its points the view is asked whether the tool goes on."""


def further_seen(
    observation: Observation,
    frame: ToolFrame,
    end: np.ndarray,
    far: float,
    mask: np.ndarray | None = None,
) -> float:
    """How much further along eef z than ``far`` the view still shows the tool (m, ≥ 0): the
    points of the end band ``end`` (eef frame) are moved down to ``far`` plus each of
    :data:`FURTHER_STEPS_M` in turn; the tool goes on while most of the moved points that
    get a depth return see their own depth or nearer, not the background past them (the
    lowest millimetres of a face are lost to an eroded mask and to the filters that drop the
    lone returns of a dark face; the depth image still shows them). A moved point on a pixel
    of ``mask`` (H, W: the tool's, without a depth return) counts for the tool too: the
    detector sees it there, where a thin or shiny blade returns no depth at all."""
    reached = 0.0
    for step in FURTHER_STEPS_M:
        moved = end.copy()
        moved[:, 2] = far + step
        on, past = _probe_votes(observation, frame, moved, mask)
        if on <= past:
            break
        reached = step
    return reached


def _probe_votes(
    observation: Observation, frame: ToolFrame, local: np.ndarray, mask: np.ndarray | None
) -> tuple[int, int]:
    """How many of the probe points ``local`` (eef frame) the view shows on the tool and how
    many it sees past (its depth there :data:`PAST_MARGIN_M` beyond the probe: the
    background). A probe on a pixel of ``mask`` (H, W: the tool's, without a depth return)
    counts as on the tool."""
    depth = observation.depth_m
    height, width = depth.shape
    world_to_camera = np.linalg.inv(observation.camera_pose.matrix())
    probes = frame.origin + local @ frame.rotation.T
    z = probes @ world_to_camera[2, :3] + world_to_camera[2, 3]
    uv = np.rint(project(observation, probes)).astype(int)
    inside = (z > 0) & (uv[:, 0] >= 0) & (uv[:, 0] < width) & (uv[:, 1] >= 0) & (uv[:, 1] < height)
    seen = np.zeros(len(probes))
    seen[inside] = depth[uv[inside, 1], uv[inside, 0]]
    past = int(((seen > 0) & (seen > z + PAST_MARGIN_M)).sum())
    on = int((seen > 0).sum()) - past
    if mask is not None:
        blank = inside & (seen == 0)
        on += int(mask[uv[blank, 1], uv[blank, 0]].sum())
    return on, past
