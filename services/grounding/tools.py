"""Tools held in the gripper: the working end (sole, felt, edge, bristles) from their segment.

A held tool hangs along the end-effector's approach axis (eef z, from the robot state at
capture time), so its working end is the far end of its points along eef z. The working
face's centre across the tool is the middle of the extent, in eef x and y, of the points in
a band at that end (the camera sees two adjacent sides of the tool, which together span both
directions).
"""

from __future__ import annotations

import numpy as np

from common.contracts.errors import GroundingError
from common.lib.perception.shapes import principal_direction
from services.grounding.objects import ObjectView
from services.grounding.parts import PartPoint

END_BAND_M = 0.01
"""Points within this distance of the far end along eef z form the working end."""
END_BAND_FRACTION = 0.25
"""…or within this fraction of the tool's length, whichever is smaller."""
MIN_END_POINTS = 8


def _require_held(view: ObjectView, part: str) -> None:
    if not view.held:
        distance = float(np.linalg.norm(view.points - view.eef.origin, axis=1).min())
        raise GroundingError(
            f"the {part} of {view.label!r} is a tool's working end, but {view.label!r} is not "
            f"in the gripper (nearest point {distance * 100:.0f} cm from the TCP)",
            hint="tool parts (sole, edge, blade, tip, bristles, felt, face) apply to a tool in "
            "hand; for other objects use top, bottom, front, …",
        )


def working_end(view: ObjectView, part: str) -> tuple[np.ndarray, np.ndarray]:
    """(band mask, eef-frame coordinates of every point) of the tool's far end along eef z."""
    _require_held(view, part)
    local = view.eef.local(view.points)
    depth = local[:, 2]
    far = float(np.percentile(depth, 99.5))
    length = far - float(np.percentile(depth, 0.5))
    band = depth >= far - min(END_BAND_M, END_BAND_FRACTION * max(length, 1e-3))
    if band.sum() < MIN_END_POINTS:
        raise GroundingError(
            f"the {part} of {view.label!r} shows only {int(band.sum())} points at its far end"
        )
    return band, local


def working_end_center(view: ObjectView, part: str) -> PartPoint:
    """Centre of the working face: far end along eef z, middle of the end band in eef x, y."""
    band, local = working_end(view, part)
    far = float(np.percentile(local[:, 2], 99.5))
    lo = np.percentile(local[band, :2], 1, axis=0)
    hi = np.percentile(local[band, :2], 99, axis=0)
    centre = view.eef.to_base(np.array([*(lo + hi) / 2.0, far]))
    size = (hi - lo) * 100
    return PartPoint(
        centre,
        int(band.sum()),
        f"far end along eef z ({far * 100:.1f} cm from the TCP), middle of its "
        f"{size[0]:.1f} × {size[1]:.1f} cm end band",
    )


def working_edge_direction(view: ObjectView, part: str, near: np.ndarray, radius_m: float):
    """Principal direction of the working end's points within ``radius_m`` of ``near``,
    signed along +eef x (the tool's own frame) and its linearity (0–1)."""
    band, _ = working_end(view, part)
    points = view.points[band]
    close = np.linalg.norm(points - near, axis=1) <= radius_m
    found = principal_direction(points[close]) if close.sum() >= MIN_END_POINTS else None
    if found is None:
        raise GroundingError(
            f"the {part} of {view.label!r} has no edge near the keypoint: "
            f"{int(close.sum())} end points within {radius_m * 100:.0f} cm"
        )
    direction, linearity = found
    if direction @ view.eef.rotation[:, 0] < 0:
        direction = -direction
    return direction, linearity, int(close.sum())
