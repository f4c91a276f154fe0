"""Geometric keypoints: a parsed part query on one object → a point with its evidence.

Dispatch from :class:`~common.lib.perception.keypoint_names.PartQuery` to the geometry in
:mod:`parts`, :mod:`containers` and :mod:`tools`. Sides move a point from the centre of a
horizontal region (top, bottom, rim, surface) to the middle of that side of its rectangle
(two sides: to the corner); on their own, sides name a vertical face.
"""

from __future__ import annotations

import numpy as np

from common.contracts.errors import GroundingError
from common.lib.perception.keypoint_names import PartQuery
from common.lib.perception.shapes import OrientedRect
from services.grounding import parts
from services.grounding.containers import Container
from services.grounding.objects import ObjectView
from services.grounding.parts import PartPoint
from services.grounding.tools import working_end_center


def _move_to_sides(
    view: ObjectView, point: PartPoint, rect: OrientedRect, query: PartQuery
) -> PartPoint:
    """Move ``point`` horizontally from the rectangle's centre to its sides/corner."""
    if not query.sides:
        return point
    offset = np.zeros(2)
    for side in query.sides:
        direction = parts.side_direction(view, side, point.position)
        midpoint, _ = rect.side_midpoint(direction)
        offset += midpoint - rect.center
    xy = rect.center + offset
    return PartPoint(
        np.array([xy[0], xy[1], point.position[2]]),
        point.n_points,
        point.note + f", moved to its {'-'.join(query.sides)} side",
    )


def _container(view: ObjectView) -> Container:
    return view.scene.memoised(("container", view.label), lambda: Container(view))


def compute_keypoint(view: ObjectView, query: PartQuery, keypoint: str) -> PartPoint:
    """The point ``query`` names on the object of ``view`` (base frame, m)."""
    if query.part == "tool" or (query.part == "bottom" and view.held):
        if query.sides:
            raise GroundingError(
                f"keypoint {keypoint!r}: a tool's working end takes no side ({query.text})"
            )
        return working_end_center(view, query.text.replace("_", " "))
    if query.part in ("rim", "inside", "lip", "handle"):
        return _container_part(view, query, keypoint)
    if query.part == "body":
        return parts.body_center(view)
    if query.part == "end":
        return parts.end_point(view, query.sides[0])
    horizontal = {
        "top": parts.top_center,
        "bottom": parts.bottom_center,
        "surface": parts.surface_center,
    }
    if query.part in horizontal:
        point = horizontal[query.part](view)
        return _move_to_sides(view, point, view.extents.footprint, query)
    if len(query.sides) != 1:
        raise GroundingError(
            f"keypoint {keypoint!r}: a face is on one side ({'-'.join(query.sides)} is an "
            "edge); for a corner name a horizontal part, e.g. top_front-left"
        )
    return parts.face_center(view, query.sides[0])


def _container_part(view: ObjectView, query: PartQuery, keypoint: str) -> PartPoint:
    container = _container(view)
    if query.part == "rim":
        return _move_to_sides(view, container.rim_center(), container.opening.rect, query)
    if query.part == "inside":
        return _move_to_sides(view, container.inside_center(), container.opening.rect, query)
    if query.sides:
        raise GroundingError(f"keypoint {keypoint!r}: a {query.part} takes no side")
    if query.part == "lip":
        return container.lip_center()
    return container.handle_center()
