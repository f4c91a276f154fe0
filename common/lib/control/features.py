"""Run-time feature values (Table I): the program's feature table + the measured robot state.

:class:`FeatureState` answers "where is this keypoint / which way does this axis point, now",
in the robot base frame (m, unit vectors):

* ``eef_tcp`` and ``eef_x|y|z`` come from the measured TCP pose (its rotation's columns);
  ``world_x|y|z`` are constant.
* Object keypoints and object-fixed axes (``surface_normal(k)``, ``edge_tangent(k)``) start at
  their grounded values from the program's feature table.
* ``along``, ``crossprod`` and ``-a`` are recomputed on every read from their (possibly
  moving) inputs; when a derived direction degenerates (two coinciding points, parallel axes)
  the last well-defined value is returned.
* An *attached* object moves rigidly with the TCP: at attach time each of its features is
  stored in TCP coordinates and is mapped back through the current TCP pose on every update.
  On detach its features stay where they were released. Objects are attached either because
  the gripper closed on them (``"grasp"``) or because a step controls one of their features
  while nobody holds them (``"carry"``: the robot is assumed to move what it controls, e.g. a
  pushed drawer; see :mod:`common.lib.control.step`).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import Literal

import numpy as np

from common.contracts.base import Pose
from common.contracts.errors import ValidationFailedError, did_you_mean
from common.contracts.features import (
    Along,
    AxisFeature,
    CrossProd,
    EdgeTangent,
    EefAxis,
    EefTcp,
    Feature,
    KeypointFeature,
    Negated,
    ObjectKeypoint,
    SurfaceNormal,
    WorldAxis,
)
from common.contracts.program import ProgramFeature
from common.lib.geometry import EPS, cross, pose_to_arrays

logger = logging.getLogger(__name__)

AttachMode = Literal["grasp", "carry"]
_AXIS_INDEX = {"x": 0, "y": 1, "z": 2}


class FeatureState:
    """Current values of a program's features; call :meth:`update` once per tick."""

    def __init__(self, table: Mapping[str, ProgramFeature]) -> None:
        self._points: dict[str, np.ndarray] = {}
        self._axes: dict[str, np.ndarray] = {}
        self._object: dict[str, str] = {}
        for text, entry in sorted(table.items()):
            definition = entry.definition
            if entry.object is not None:
                self._object[text] = entry.object
            if isinstance(definition, ObjectKeypoint) and entry.value is not None:
                self._points[text] = np.array(entry.value, dtype=float)
            elif isinstance(definition, SurfaceNormal | EdgeTangent) and entry.value is not None:
                self._axes[text] = np.array(entry.value, dtype=float)
                if text not in self._object:
                    at_entry = table.get(str(definition.at))
                    if at_entry is not None and at_entry.object is not None:
                        self._object[text] = at_entry.object
        self._tcp_position = np.zeros(3)
        self._tcp_rotation = np.eye(3)
        self._attached: dict[str, AttachMode] = {}
        self._local: dict[str, np.ndarray] = {}
        self._last_direction: dict[str, np.ndarray] = {}

    # --- robot state ------------------------------------------------------------------------
    def update(self, tcp_pose: Pose) -> None:
        """Take the measured TCP pose (base frame) and move every attached feature with it."""
        self._tcp_position, self._tcp_rotation = pose_to_arrays(tcp_pose)
        for text, local in self._local.items():
            if text in self._points:
                self._points[text] = self._tcp_position + self._tcp_rotation @ local
            else:
                self._axes[text] = self._tcp_rotation @ local

    @property
    def tcp_position(self) -> np.ndarray:
        """Measured TCP position (m, base frame)."""
        return self._tcp_position

    @property
    def tcp_rotation(self) -> np.ndarray:
        """Measured TCP rotation (columns: eef x, y = pinch, z = approach; base frame)."""
        return self._tcp_rotation

    # --- values -------------------------------------------------------------------------------
    def point(self, feature: KeypointFeature) -> np.ndarray:
        """Current position (m, base frame) of a keypoint."""
        if isinstance(feature, EefTcp):
            return self._tcp_position.copy()
        try:
            return self._points[feature.name].copy()
        except KeyError:
            raise ValidationFailedError(
                f"keypoint {feature.name!r} has no value in the program"
                + did_you_mean(feature.name, self._points)
            ) from None

    def axis(self, feature: AxisFeature) -> np.ndarray:
        """Current unit direction (base frame) of an axis."""
        if isinstance(feature, EefAxis):
            return self._tcp_rotation[:, _AXIS_INDEX[feature.axis]].copy()
        if isinstance(feature, WorldAxis):
            return np.eye(3)[_AXIS_INDEX[feature.axis]]
        if isinstance(feature, Negated):
            return -self.axis(feature.axis)
        if isinstance(feature, Along):
            return self._derived(feature, self.point(feature.end) - self.point(feature.start))
        if isinstance(feature, CrossProd):
            return self._derived(
                feature, cross(self.axis(feature.first), self.axis(feature.second))
            )
        text = str(feature)
        try:
            return self._axes[text].copy()
        except KeyError:
            raise ValidationFailedError(
                f"axis {text!r} has no value in the program" + did_you_mean(text, self._axes)
            ) from None

    def value(self, feature: Feature) -> np.ndarray:
        """:meth:`point` for keypoints, :meth:`axis` for axes."""
        if isinstance(feature, EefTcp | ObjectKeypoint):
            return self.point(feature)
        return self.axis(feature)

    def _derived(self, feature: Feature, vector: np.ndarray) -> np.ndarray:
        text = str(feature)
        norm = float(np.linalg.norm(vector))
        if norm > 1e-6:
            self._last_direction[text] = vector / norm
        elif text not in self._last_direction:
            raise ValidationFailedError(f"{text} is degenerate (its inputs coincide)")
        return self._last_direction[text].copy()

    # --- which features move with the robot ---------------------------------------------------
    def objects_of(self, feature: Feature) -> tuple[str, ...]:
        """The objects a feature lies on (via its keypoints and object-fixed axes), sorted."""
        found: set[str] = set()
        self._collect_objects(feature, found)
        return tuple(sorted(found))

    def _collect_objects(self, feature: Feature, found: set[str]) -> None:
        text = str(feature)
        if text in self._object:
            found.add(self._object[text])
        if isinstance(feature, Negated):
            self._collect_objects(feature.axis, found)
        elif isinstance(feature, CrossProd):
            self._collect_objects(feature.first, found)
            self._collect_objects(feature.second, found)
        elif isinstance(feature, Along):
            self._collect_objects(feature.start, found)
            self._collect_objects(feature.end, found)

    def moves_with_robot(self, feature: Feature) -> bool:
        """True if the robot moves this feature: eef features, attached objects, derived."""
        if isinstance(feature, EefTcp | EefAxis):
            return True
        if isinstance(feature, WorldAxis):
            return False
        if isinstance(feature, Negated):
            return self.moves_with_robot(feature.axis)
        if isinstance(feature, CrossProd):
            return self.moves_with_robot(feature.first) or self.moves_with_robot(feature.second)
        if isinstance(feature, Along):
            return self.moves_with_robot(feature.start) or self.moves_with_robot(feature.end)
        return str(feature) in self._local

    def lever_arm(self, feature: KeypointFeature) -> np.ndarray | None:
        """``point − TCP`` (m, base frame) for a point that moves with the TCP, else None."""
        if isinstance(feature, EefTcp):
            return np.zeros(3)
        if feature.name in self._local:
            return self._points[feature.name] - self._tcp_position
        return None

    # --- attachment ---------------------------------------------------------------------------
    @property
    def attached(self) -> dict[str, AttachMode]:
        """Attached object → how (``grasp`` or ``carry``)."""
        return dict(self._attached)

    def object_names(self) -> tuple[str, ...]:
        """Every object that owns a feature in the table, sorted."""
        return tuple(sorted(set(self._object.values())))

    def nearest_object(self, radius_m: float) -> str | None:
        """The object with a keypoint nearest the TCP, if that keypoint is within ``radius_m``."""
        best: tuple[float, str] | None = None
        for text, position in sorted(self._points.items()):
            owner = self._object.get(text)
            if owner is None:
                continue
            distance = float(np.linalg.norm(position - self._tcp_position))
            if distance <= radius_m and (best is None or distance < best[0] - EPS):
                best = (distance, owner)
        return None if best is None else best[1]

    def attach(self, owner: str, mode: AttachMode = "grasp") -> None:
        """Make every feature of ``owner`` move rigidly with the TCP from now on."""
        if owner not in self._object.values():
            raise ValidationFailedError(
                f"cannot attach unknown object {owner!r}" + did_you_mean(owner, self.object_names())
            )
        if owner in self._attached:
            if mode == "grasp":
                self._attached[owner] = mode
            return
        self._attached[owner] = mode
        inverse = self._tcp_rotation.T
        for text, obj in self._object.items():
            if obj != owner:
                continue
            if text in self._points:
                self._local[text] = inverse @ (self._points[text] - self._tcp_position)
            elif text in self._axes:
                self._local[text] = inverse @ self._axes[text]
        logger.debug("attached %s (%s)", owner, mode)

    def detach(self, owner: str) -> None:
        """Stop moving ``owner`` with the TCP; its features stay where they are now."""
        if self._attached.pop(owner, None) is None:
            return
        for text in [t for t, obj in self._object.items() if obj == owner]:
            self._local.pop(text, None)
        logger.debug("detached %s", owner)

    def detach_all(self, mode: AttachMode) -> tuple[str, ...]:
        """Detach every object attached as ``mode``; returns their names."""
        names = tuple(sorted(o for o, m in self._attached.items() if m == mode))
        for owner in names:
            self.detach(owner)
        return names


class Reference:
    """A reference feature: read live, or once at the step's start if it moves with the robot.

    A reference that moves with the robot (``eef_tcp``, an eef axis, a feature of a held
    object) would chase the controlled feature; reading it at the step's start turns it into
    "relative to where the robot was", e.g. ``PosAlign(eef_tcp, eef_tcp, world_z, 0.15)``
    lifts the TCP by 15 cm.
    """

    def __init__(self, features: FeatureState, feature: Feature) -> None:
        self.feature = feature
        self._frozen = features.value(feature) if features.moves_with_robot(feature) else None

    @property
    def frozen(self) -> bool:
        """True if the value was fixed at the step's start."""
        return self._frozen is not None

    def value(self, features: FeatureState) -> np.ndarray:
        """The current value (m or unit vector, base frame)."""
        return self._frozen.copy() if self._frozen is not None else features.value(self.feature)
