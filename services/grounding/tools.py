"""Tools held in the gripper: the working end (sole, felt, edge, bristles) from their segment.

Which segment is the tool in hand, and where its working end is (the far end of its points
along eef z, centred across the tool), are the perception library's rules
(:mod:`common.lib.perception.held`); here they become keypoints and edge directions with
their evidence.
"""

from __future__ import annotations

import numpy as np

from common.contracts.errors import GroundingError
from common.lib.perception.held import MIN_END_POINTS, WorkingEnd, working_end
from common.lib.perception.shapes import principal_direction
from services.grounding.objects import ObjectView
from services.grounding.parts import PartPoint


def _held_end(view: ObjectView, part: str) -> WorkingEnd:
    """The working end of the tool of ``view``; an error when it is not in the gripper."""
    if not view.held:
        distance = float(np.linalg.norm(view.points - view.eef.origin, axis=1).min())
        raise GroundingError(
            f"the {part} of {view.label!r} is a tool's working end, but {view.label!r} is not "
            f"in the gripper (nearest point {distance * 100:.0f} cm from the TCP)",
            hint="tool parts (sole, edge, blade, tip, bristles, felt, face) apply to a tool in "
            "hand; for other objects use top, bottom, front, …",
        )
    return working_end(view.cloud, view.eef, part, view.scene.observation)


def working_end_center(view: ObjectView, part: str) -> PartPoint:
    """Centre of the working face: far end along eef z, middle of the lower part in eef x, y."""
    end = _held_end(view, part)
    size = end.size_m * 100
    return PartPoint(
        end.center,
        int(end.band.sum()),
        f"far end along eef z ({end.far_m * 100:.1f} cm from the TCP) of the points joined "
        f"to the fingers, middle of its {size[0]:.1f} × {size[1]:.1f} cm lower part",
    )


def working_edge_direction(view: ObjectView, part: str, near: np.ndarray, radius_m: float):
    """Principal direction of the working end's points within ``radius_m`` of ``near`` (of
    all of them when too few are that close), signed along +eef x (the tool's own frame) and
    its linearity (0–1).

    The tool hangs from the fingers along eef z and its working edge runs across that axis,
    so the points are flattened onto the plane across eef z first: the depth noise along an
    oblique view, which the few end points of a thin blade do not average out, would tip the
    edge out of that plane."""
    end = _held_end(view, part)
    points = np.vstack([view.points[end.band], end.ranged])
    close = np.linalg.norm(points - near, axis=1) <= radius_m
    if close.sum() < MIN_END_POINTS:
        # the keypoint lies where the view returned little of the edge (a blade's middle
        # placed from its seen ends): the whole end band gives the edge's direction
        close = np.ones(len(points), dtype=bool)
    hanging = view.eef.rotation[:, 2]
    flat = points[close] - np.outer(points[close] @ hanging, hanging)
    found = principal_direction(flat) if close.sum() >= MIN_END_POINTS else None
    if found is None:
        raise GroundingError(
            f"the {part} of {view.label!r} has no edge near the keypoint: "
            f"{int(close.sum())} end points within {radius_m * 100:.0f} cm or in the end band "
            f"(need {MIN_END_POINTS})"
        )
    direction, linearity = found
    if direction @ view.eef.rotation[:, 0] < 0:
        direction = -direction
    return direction, linearity, int(close.sum())
