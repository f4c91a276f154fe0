"""Run-time feature values (Table I): the program's feature table + the measured robot state.

:class:`FeatureState` answers "where is this keypoint / which way does this axis point, now",
in the robot base frame (m, unit vectors). Each kind says how (its ``current`` rule, by its
role, see :mod:`.base`):

* robot-state features (``eef_tcp``, ``eef_x|y|z``) come from the measured TCP pose (its
  rotation's columns); fixed ones (``world_x|y|z``) are constant.
* Grounded features (object keypoints, ``surface_normal(k)``, ``edge_tangent(k)``) start at
  their values from the program's feature table (:meth:`FeatureState.stored`).
* Derived ones (``along``, ``crossprod``, ``-a``) are recomputed on every read from their
  (possibly moving) inputs; when a derived direction degenerates (two coinciding points,
  parallel axes) the last well-defined value is returned (:meth:`FeatureState.direction`).
* An *attached* object moves rigidly with the TCP: at attach time each of its features is
  stored in TCP coordinates and is mapped back through the current TCP pose on every update.
  On detach its features stay where they were released. Objects are attached either because
  the gripper closed on them (``"grasp"``) or because a step controls one of their features
  while nobody holds them (``"carry"``: the robot is assumed to move what it controls, e.g. a
  pushed drawer; see :mod:`common.lib.control.step`).

:class:`Reference` is how a controller reads its reference feature.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import TYPE_CHECKING, Literal

import numpy as np

from common.contracts.base import Pose
from common.contracts.errors import ValidationFailedError, did_you_mean
from common.lib.control.features.base import FeatureBase, KeypointFeature
from common.lib.geometry import EPS, pose_to_arrays, vector_norm

if TYPE_CHECKING:
    from common.contracts.program import ProgramFeature

logger = logging.getLogger(__name__)

AttachMode = Literal["grasp", "carry"]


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
            if definition.role != "grounded" or entry.value is None:
                continue
            if isinstance(definition, KeypointFeature):
                self._points[text] = np.array(entry.value, dtype=float)
                continue
            self._axes[text] = np.array(entry.value, dtype=float)
            anchor = definition.anchor()
            if text not in self._object and anchor is not None:
                anchor_entry = table.get(str(anchor))
                if anchor_entry is not None and anchor_entry.object is not None:
                    self._object[text] = anchor_entry.object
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
        return feature.current(self)

    def axis(self, feature: FeatureBase) -> np.ndarray:
        """Current unit direction (base frame) of an axis."""
        return feature.current(self)

    def value(self, feature: FeatureBase) -> np.ndarray:
        """:meth:`point` for keypoints, :meth:`axis` for axes."""
        return feature.current(self)

    def stored(self, feature: FeatureBase) -> np.ndarray:
        """The value of a grounded feature: from the program, moved with the TCP if attached."""
        text = str(feature)
        if isinstance(feature, KeypointFeature):
            values, what = self._points, "keypoint"
        else:
            values, what = self._axes, "axis"
        try:
            return values[text].copy()
        except KeyError:
            raise ValidationFailedError(
                f"{what} {text!r} has no value in the program" + did_you_mean(text, values)
            ) from None

    def direction(self, feature: FeatureBase, vector: np.ndarray) -> np.ndarray:
        """``vector`` normalised: the value of a derived direction ``feature``.

        When ``vector`` degenerates (coinciding points, parallel axes) the last well-defined
        value of ``feature`` is returned; without one it is a ValidationFailedError.
        """
        text = str(feature)
        norm = vector_norm(vector)
        if norm > 1e-6:
            self._last_direction[text] = vector / norm
        elif text not in self._last_direction:
            raise ValidationFailedError(f"{text} is degenerate (its inputs coincide)")
        return self._last_direction[text].copy()

    # --- which features move with the robot ---------------------------------------------------
    def objects_of(self, feature: FeatureBase) -> tuple[str, ...]:
        """The objects a feature lies on (via its keypoints and object-fixed axes), sorted."""
        found: set[str] = set()
        self._collect_objects(feature, found)
        return tuple(sorted(found))

    def _collect_objects(self, feature: FeatureBase, found: set[str]) -> None:
        text = str(feature)
        if text in self._object:
            found.add(self._object[text])
        for source in feature.inputs():
            self._collect_objects(source, found)

    def moves_with_robot(self, feature: FeatureBase) -> bool:
        """True if the robot moves this feature: robot-state ones, attached objects' ones and
        derived ones with such an input."""
        if feature.role == "robot":
            return True
        if feature.role == "fixed":
            return False
        if feature.role == "derived":
            return any(self.moves_with_robot(source) for source in feature.inputs())
        return str(feature) in self._local

    def lever_arm(self, feature: KeypointFeature) -> np.ndarray | None:
        """``point − TCP`` (m, base frame) for a point that moves with the TCP, else None."""
        if feature.role == "robot":
            return feature.current(self) - self._tcp_position
        if str(feature) in self._local:
            return self._points[str(feature)] - self._tcp_position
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
            distance = vector_norm(position - self._tcp_position)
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

    # --- re-grounding ---------------------------------------------------------------------
    def reground(
        self, before: Mapping[str, ProgramFeature], after: Mapping[str, ProgramFeature]
    ) -> dict[str, float]:
        """Take what a re-grounding changed between two feature tables (the running
        program's, ``before``, and the recompiled one's, ``after``) for every grounded
        feature that does not move with the TCP. A value the re-grounding kept is not taken:
        the feature may have moved since (an object carried and released). Features of held
        objects keep following the gripper. Returns each keypoint taken, and how far it
        moved from where the executor had it (m)."""
        moved: dict[str, float] = {}
        for text, entry in sorted(after.items()):
            if entry.object is not None:
                self._object.setdefault(text, entry.object)
            if text in self._local or entry.definition.role != "grounded" or entry.value is None:
                continue
            old = before.get(text)
            if old is not None and old.value == entry.value:
                continue
            value = np.array(entry.value, dtype=float)
            if not isinstance(entry.definition, KeypointFeature):
                self._axes[text] = value
                continue
            if text in self._points:
                moved[text] = vector_norm(value - self._points[text])
            self._points[text] = value
        return moved


HELD_CONVENTION = (
    "Keypoints and axes of an object the gripper holds move with the gripper from the moment "
    "it closes on it: to carry an object, close on it, then control its keypoint."
)
"""How a held object's features move (:meth:`FeatureState.moves_with_robot`), as the
prompts state it."""

REFERENCE_CONVENTION = (
    "A reference that moves with the robot (`eef_tcp`, an eef axis, a feature of a held "
    "object) is read once, at the step's start: `PosAlign(eef_tcp, eef_tcp, axis=world_z, "
    "offset=0.1)` lifts the gripper 10 cm from where the step found it."
)
""":class:`Reference`'s rule, as the prompts state it."""


class Reference:
    """A reference feature: read live, or once at the step's start if it moves with the robot.

    A reference that moves with the robot (``eef_tcp``, an eef axis, a feature of a held
    object) would chase the controlled feature; reading it at the step's start turns it into
    "relative to where the robot was", e.g. ``PosAlign(eef_tcp, eef_tcp, world_z, 0.15)``
    lifts the TCP by 15 cm.
    """

    def __init__(self, features: FeatureState, feature: FeatureBase) -> None:
        self.feature = feature
        self._frozen = features.value(feature) if features.moves_with_robot(feature) else None

    @property
    def frozen(self) -> bool:
        """True if the value was fixed at the step's start."""
        return self._frozen is not None

    def value(self, features: FeatureState) -> np.ndarray:
        """The current value (m or unit vector, base frame)."""
        return self._frozen.copy() if self._frozen is not None else features.value(self.feature)
