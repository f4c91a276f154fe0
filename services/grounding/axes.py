"""Axes: surface normals, edge tangents, derived directions, eef and world axes (base frame).

* ``surface_normal(k)``: open3d normals of the points around k (the keypoint's own object
  when it shows enough points there, else every surface there but the robot's), the
  direction most of them agree on, facing the camera (= out of the visible surface);
* ``edge_tangent(k)``: the principal direction of the edge points near k — for a tool in
  the gripper the points of its working end, signed along +eef x; for other objects the
  points on the outline of its mask, signed to run left → right in the image;
* ``along(k1, k2)``, ``crossprod(a1, a2)``, ``-a``: computed from the grounded inputs;
* ``eef_x|y|z``: the TCP rotation of the robot state at capture time; ``world_x|y|z``: fixed.

Every degenerate case (no points, a direction without a preferred orientation, coinciding
keypoints, parallel axes) raises
:class:`~common.contracts.errors.GroundingError` naming the feature.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from common.contracts.errors import GroundingError
from common.contracts.features import (
    Along,
    AxisFeature,
    CrossProd,
    EdgeTangent,
    EefAxis,
    KeypointFeature,
    Negated,
    ObjectKeypoint,
    SurfaceNormal,
    WorldAxis,
)
from common.contracts.grounding import Evidence, GroundedAxis, GroundedKeypoint
from common.lib.perception.held import tool_frame
from common.lib.perception.normals import (
    FLAT_MIN_POINTS,
    NormalEstimate,
    flat_normal,
    flat_patch,
    local_normal,
)
from common.lib.perception.pointcloud import SceneCloud
from common.lib.perception.shapes import principal_direction
from services.grounding.objects import ObjectView
from services.grounding.tools import working_edge_direction

NORMAL_RADIUS_M = 0.02
MIN_NORMAL_POINTS = 10
EDGE_RADIUS_M = 0.04
MIN_LINEARITY = 0.5
"""An edge's points must be spread mostly along one direction (1 − λ₂/λ₁ ≥ 0.5)."""
MIN_ALONG_M = 0.001
MIN_CROSS_SINE = float(np.sin(np.radians(2.0)))
"""crossprod of axes closer than 2° to parallel has no reliable direction."""

KeypointLookup = Callable[[KeypointFeature], GroundedKeypoint]
ViewLookup = Callable[[str], ObjectView]


def _unit(vector: np.ndarray) -> tuple[float, float, float]:
    v = np.asarray(vector, dtype=float)
    v = v / np.linalg.norm(v)
    return (float(v[0]), float(v[1]), float(v[2]))


class AxisGrounder:
    """Grounds axis features once the keypoints they depend on are grounded; an axis in
    ``known`` (grounded already) is taken from there, also as another's input."""

    def __init__(
        self,
        keypoint: KeypointLookup,
        view: ViewLookup,
        scene: SceneCloud,
        known: Mapping[str, GroundedAxis] | None = None,
    ) -> None:
        self.keypoint = keypoint
        self.view = view
        self.scene = scene
        self.known = known if known is not None else {}

    def ground(self, feature: AxisFeature) -> GroundedAxis:
        """The unit vector of ``feature`` with its evidence."""
        if str(feature) in self.known:
            return self.known[str(feature)]
        handlers = {
            WorldAxis: self._world,
            EefAxis: self._eef,
            Negated: self._negated,
            Along: self._along,
            CrossProd: self._crossprod,
            SurfaceNormal: self._surface_normal,
            EdgeTangent: self._edge_tangent,
        }
        return handlers[type(feature)](feature)  # type: ignore[operator]

    def _world(self, feature: WorldAxis) -> GroundedAxis:
        vector = np.eye(3)["xyz".index(feature.axis)]
        return GroundedAxis(vector=_unit(vector), evidence=Evidence(method="fixed"))

    def _eef(self, feature: EefAxis) -> GroundedAxis:
        rotation = tool_frame(self.scene.observation).rotation
        return GroundedAxis(
            vector=_unit(rotation[:, "xyz".index(feature.axis)]),
            evidence=Evidence(method="robot_state", note="TCP rotation at capture time"),
        )

    def _negated(self, feature: Negated) -> GroundedAxis:
        inner = self.ground(feature.axis)
        return GroundedAxis(
            vector=_unit(-np.array(inner.vector)),
            object=inner.object,
            evidence=Evidence(method="derived", note=f"opposite of {feature.axis}"),
        )

    def _along(self, feature: Along) -> GroundedAxis:
        start = np.array(self.keypoint(feature.start).position)
        end = np.array(self.keypoint(feature.end).position)
        distance = float(np.linalg.norm(end - start))
        if distance < MIN_ALONG_M:
            raise GroundingError(
                f"{feature} is degenerate: {feature.start} and {feature.end} are "
                f"{distance * 1e3:.2f} mm apart (need ≥ {MIN_ALONG_M * 1e3:.0f} mm)"
            )
        return GroundedAxis(
            vector=_unit(end - start),
            evidence=Evidence(method="derived", note=f"{distance * 100:.1f} cm apart"),
        )

    def _crossprod(self, feature: CrossProd) -> GroundedAxis:
        first = np.array(self.ground(feature.first).vector)
        second = np.array(self.ground(feature.second).vector)
        product = np.cross(first, second)
        sine = float(np.linalg.norm(product))
        if sine < MIN_CROSS_SINE:
            angle = float(np.degrees(np.arccos(np.clip(abs(first @ second), -1.0, 1.0))))
            raise GroundingError(
                f"{feature} is degenerate: {feature.first} and {feature.second} are "
                f"{angle:.1f}° from parallel (need ≥ 2°)"
            )
        return GroundedAxis(
            vector=_unit(product),
            evidence=Evidence(method="derived", note=f"sin of the angle between {sine:.3f}"),
        )

    def _object_view(self, feature: SurfaceNormal | EdgeTangent) -> tuple[ObjectView, np.ndarray]:
        if not isinstance(feature.at, ObjectKeypoint):
            raise GroundingError(
                f"{feature}: eef_tcp is not on a surface; use an object keypoint or eef_x|y|z"
            )
        grounded = self.keypoint(feature.at)
        if grounded.object is None:
            raise GroundingError(f"{feature}: keypoint {feature.at} lies on no object")
        return self.view(grounded.object), np.array(grounded.position)

    def _surface_normal(self, feature: SurfaceNormal) -> GroundedAxis:
        view, at = self._object_view(feature)
        points = view.points
        near = np.linalg.norm(points - at, axis=1) <= NORMAL_RADIUS_M
        source = view.label
        if near.sum() < MIN_NORMAL_POINTS:
            points, source = self._surfaces_around(view, at), "the surfaces around it"
        estimate = self._surface_under_mark(view, at)
        if estimate is not None:
            note = (
                f"plane of the surfaces around {view.label} it lies on: {estimate.n_agreeing} of "
                f"{estimate.n_points} points within 2.5 noise deviations, facing the camera"
            )
        else:
            estimate = local_normal(points, at, view.camera, radius_m=NORMAL_RADIUS_M)
            if estimate is None or estimate.n_agreeing < 3:
                raise GroundingError(
                    f"{feature} is degenerate: no surface points within "
                    f"{4 * NORMAL_RADIUS_M * 100:.0f} cm of {feature.at}"
                )
            note = (
                f"open3d normals of {source}: {estimate.n_agreeing} agree within 20° "
                f"(mean spread {estimate.spread_deg:.1f}°), facing the camera"
            )
        return GroundedAxis(
            vector=_unit(estimate.normal),
            object=view.label,
            evidence=Evidence(
                method="normal_fit",
                segment_id=view.cloud.segment_id,
                segment_label=view.label,
                n_points=estimate.n_points,
                note=note,
            ),
        )

    def _surface_under_mark(self, view: ObjectView, at: np.ndarray) -> NormalEstimate | None:
        """The plane through ``at`` that the surrounding surfaces hold, for an object that is
        a flat mark on them (a scribble on a board): its own points near ``at`` are too few
        to hold a plane or lie on one. Its points are thin strokes, a mask eroded by a pixel
        or two leaves few of them and their per-point normals are noise; the board around it
        shows hundreds. None for anything else or where no one plane holds the surroundings."""
        own = view.points[np.linalg.norm(view.points - at, axis=1) <= 4 * NORMAL_RADIUS_M]
        if len(own) >= FLAT_MIN_POINTS and flat_patch(own, view.camera) is None:
            return None
        return flat_normal(self._surfaces_around(view, at), at, view.camera)

    def _surfaces_around(self, view: ObjectView, at: np.ndarray) -> np.ndarray:
        """Every visible point but the robot's within 8 cm of ``at`` (for a keypoint that
        lies between its object's points, e.g. the centre of a scribble on a board)."""
        scene = self.scene
        excluded = [sid for sid, label in scene.labels.items() if label == "robot"]
        seg = scene.observation.segmentation
        mask = np.isfinite(scene.points[..., 0]) & ~np.isin(seg, excluded)
        points = scene.points[mask]
        near = np.linalg.norm(points - at, axis=1) <= 4 * NORMAL_RADIUS_M
        return points[near]

    def _edge_tangent(self, feature: EdgeTangent) -> GroundedAxis:
        view, at = self._object_view(feature)
        if view.held:
            direction, linearity, n = working_edge_direction(
                view, "edge", at, radius_m=EDGE_RADIUS_M
            )
            note = "principal direction of the tool's working end, along +eef x"
        else:
            direction, linearity, n = self._outline_direction(feature, view, at)
            note = "principal direction of the object's outline, left → right in the image"
        if linearity < MIN_LINEARITY:
            raise GroundingError(
                f"{feature} is degenerate: the points near {feature.at} follow no edge "
                f"(linearity {linearity:.2f} < {MIN_LINEARITY})"
            )
        return GroundedAxis(
            vector=_unit(direction),
            object=view.label,
            evidence=Evidence(
                method="edge_fit",
                segment_id=view.cloud.segment_id,
                segment_label=view.label,
                n_points=n,
                note=f"{note} (linearity {linearity:.2f})",
            ),
        )

    def _outline_direction(self, feature: EdgeTangent, view: ObjectView, at: np.ndarray):
        seg = self.scene.observation.segmentation
        mask = seg == view.cloud.segment_id
        inner = mask.copy()
        inner[1:-1, 1:-1] = (
            mask[1:-1, 1:-1] & mask[:-2, 1:-1] & mask[2:, 1:-1] & mask[1:-1, :-2] & mask[1:-1, 2:]
        )
        outline = mask & ~inner
        u, v = view.cloud.pixels[:, 0], view.cloud.pixels[:, 1]
        on_edge = outline[v, u]
        points = view.points[on_edge]
        close = np.linalg.norm(points - at, axis=1) <= EDGE_RADIUS_M
        found = principal_direction(points[close]) if close.sum() >= 5 else None
        if found is None:
            raise GroundingError(
                f"{feature} is degenerate: no edge of {view.label!r} within "
                f"{EDGE_RADIUS_M * 100:.0f} cm of {feature.at}"
            )
        direction, linearity = found
        rotation = self.scene.observation.camera_pose.rotation()
        if direction @ rotation[:, 0] < 0:  # camera x = image right
            direction = -direction
        return direction, linearity, int(close.sum())
