"""Orchestration: a lifted skill + an observation → the ``grounding`` artifact's content.

The features a skill requests are closed over their inputs (``along(k1,k2)`` needs k1 and
k2), object keypoints are located by a :class:`KeypointLocator` (the geometric grounder, or
VLM pointing), ``eef_tcp`` comes from the robot state at capture time, and axes are computed
from the grounded keypoints (:mod:`services.grounding.axes`). Every requested feature is in
the result, eef and world features included (method ``robot_state`` / ``fixed``; the
executor re-evaluates them live). Failures are collected over all features and raised
together as one GroundingError naming each feature.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Protocol, TypeVar

import numpy as np

from common.contracts.artifact import ProviderCall
from common.contracts.errors import GroundingError, Gta2Error
from common.contracts.features import (
    Along,
    CrossProd,
    EefTcp,
    FeatureBase,
    Negated,
    ObjectKeypoint,
    is_keypoint,
)
from common.contracts.grounding import Evidence, GroundedAxis, GroundedKeypoint, Grounding
from common.contracts.observation import Observation
from common.lib.perception.keypoint_names import KeypointName, all_words, parse_part, split_keypoint
from common.lib.perception.pointcloud import SceneCloud, project
from common.runtime.output import StageOutput
from services.grounding.axes import AxisGrounder
from services.grounding.keypoints import compute_keypoint
from services.grounding.objects import ObjectView


class GroundingContext:
    """One observation, its cloud, and the object views shared by all features.

    ``overrides`` maps a keypoint name to the label it must be grounded on (set by feedback
    such as "use the other nut"); ``splits`` maps a keypoint name to its object label and
    part words outright (a re-grounding keeps an object's identity under a new label);
    ``scene`` is the observation's cloud when the caller has it.
    """

    def __init__(
        self,
        observation: Observation,
        overrides: dict[str, str] | None = None,
        *,
        scene: SceneCloud | None = None,
    ):
        self.observation = observation
        self.scene = scene if scene is not None else SceneCloud(observation)
        self.overrides = dict(overrides or {})
        self.splits: dict[str, KeypointName] = {}
        self._views: dict[str, ObjectView] = {}

    def fresh(self) -> GroundingContext:
        """A context on the same observation (cloud and object views shared), no overrides."""
        other = GroundingContext.__new__(GroundingContext)
        other.observation, other.scene, other._views = self.observation, self.scene, self._views
        other.overrides, other.splits = {}, {}
        return other

    @property
    def labels(self) -> list[str]:
        return sorted(set(self.observation.labels.values()))

    def view(self, label: str) -> ObjectView:
        """The (cached) view of the object labelled exactly ``label``."""
        if label not in self._views:
            self._views[label] = ObjectView(self.scene, label)
        return self._views[label]

    def split(self, keypoint: ObjectKeypoint) -> KeypointName:
        """The object label and part words of a keypoint name (splits, then overrides)."""
        if keypoint.name in self.splits:
            return self.splits[keypoint.name]
        found = split_keypoint(keypoint.name, self.labels, all_words())
        label = self.overrides.get(keypoint.name)
        return (
            found
            if label is None
            else KeypointName(found.name, label, found.object_words, found.part_words)
        )

    def pixel_of(self, position: np.ndarray) -> tuple[float, float] | None:
        """(u, v) of a base-frame point, None behind the camera."""
        uv = project(self.observation, np.asarray(position, dtype=float)[None, :])[0]
        return (float(uv[0]), float(uv[1])) if np.all(np.isfinite(uv)) else None


@dataclass
class Located:
    """What a locator found: grounded keypoints, an error per failed one, provider calls."""

    found: dict[str, GroundedKeypoint] = field(default_factory=dict)
    errors: dict[str, str] = field(default_factory=dict)
    calls: list[ProviderCall] = field(default_factory=list)
    provider: str = "geometric"
    model: str = ""


class KeypointLocator(Protocol):
    """Finds object keypoints in one observation."""

    def locate(self, keypoints: Sequence[ObjectKeypoint], context: GroundingContext) -> Located:
        """Ground ``keypoints``; failures go to ``Located.errors`` by keypoint name."""
        ...


class GroundingResult(StageOutput):
    """The grounding (``content``) and what it cost (provider calls of the VLM backend)."""

    @property
    def grounding(self) -> Grounding:
        """The grounding itself."""
        assert isinstance(self.content, Grounding)
        return self.content


class GeometricLocator:
    """The embedded default: part/location geometry on the keypoint's object cloud."""

    def locate(self, keypoints: Sequence[ObjectKeypoint], context: GroundingContext) -> Located:
        located = Located(provider="geometric")
        for keypoint in keypoints:
            try:
                located.found[keypoint.name] = self.one(keypoint, context)
            except Gta2Error as exc:
                located.errors[keypoint.name] = str(exc)
        return located

    def one(self, keypoint: ObjectKeypoint, context: GroundingContext) -> GroundedKeypoint:
        split = context.split(keypoint)
        query = parse_part(split.part_words, keypoint=keypoint.name)
        view = context.view(split.label)
        point = compute_keypoint(view, query, keypoint.name)
        return GroundedKeypoint(
            position=tuple(float(c) for c in point.position),  # type: ignore[arg-type]
            object=split.label,
            evidence=Evidence(
                method="geometric",
                pixel=context.pixel_of(point.position),
                segment_id=view.cloud.segment_id,
                segment_label=split.label,
                n_points=point.n_points,
                note=point.note + (f"; {view.cloud.ranged}" if view.cloud.ranged else ""),
            ),
        )


def feature_closure(features: Iterable[FeatureBase]) -> list[FeatureBase]:
    """The features and every feature they are computed from, inputs first, unique."""
    ordered: dict[str, FeatureBase] = {}
    for feature in features:
        _visit_inputs_first(feature, ordered)
    return list(ordered.values())


def _visit_inputs_first(feature: FeatureBase, ordered: dict[str, FeatureBase]) -> None:
    # a module function, not a closure calling itself: that closure is a reference cycle
    if isinstance(feature, Along):
        inputs: Iterable[FeatureBase] = (feature.start, feature.end)
    elif isinstance(feature, CrossProd):
        inputs = (feature.first, feature.second)
    elif isinstance(feature, Negated):
        inputs = (feature.axis,)
    else:
        inputs = (keypoint for keypoint in feature.keypoints() if keypoint is not feature)
    for source in inputs:
        _visit_inputs_first(source, ordered)
    ordered.setdefault(str(feature), feature)


Grounded = TypeVar("Grounded", GroundedKeypoint, GroundedAxis)


def kept_value(value: Grounded, note: str) -> Grounded:
    """``value`` unchanged, with ``note`` added to its evidence (why it was kept; a reason
    given already is not repeated)."""
    notes = [n for n in value.evidence.note.split("; ") if n]
    evidence = value.evidence.model_copy(
        update={"note": "; ".join(notes if note in notes else [*notes, note])}
    )
    return value.model_copy(update={"evidence": evidence})


def eef_keypoint(observation: Observation) -> GroundedKeypoint:
    """``eef_tcp`` at capture time (base frame)."""
    position = observation.robot_state.tcp_pose.position
    return GroundedKeypoint(
        position=tuple(float(c) for c in position),  # type: ignore[arg-type]
        evidence=Evidence(method="robot_state", note="TCP position at capture time"),
    )


def ground_features(
    features: Iterable[FeatureBase],
    context: GroundingContext,
    locator: KeypointLocator,
    *,
    known: Grounding | None = None,
    fallback: Grounding | None = None,
) -> GroundingResult:
    """Ground every feature (and its inputs); ``known`` values are reused, not recomputed; a
    feature that cannot be grounded takes its ``fallback`` value, if it has one.

    Raises one GroundingError listing every other feature that could not be grounded.
    """
    closure = feature_closure(features)
    keypoints: dict[str, GroundedKeypoint] = dict(known.keypoints) if known else {}
    axes: dict[str, GroundedAxis] = dict(known.axes) if known else {}
    errors: dict[str, str] = {}
    wanted = [f for f in closure if isinstance(f, ObjectKeypoint) and f.name not in keypoints]
    located = locator.locate(wanted, context) if wanted else Located()
    keypoints.update(located.found)
    errors.update(located.errors)
    if fallback is not None:
        for name in [n for n in errors if n in fallback.keypoints]:
            keypoints[name] = kept_value(
                fallback.keypoints[name], f"not found again ({errors.pop(name)}): kept"
            )
    if any(isinstance(f, EefTcp) for f in closure):
        keypoints.setdefault("eef_tcp", eef_keypoint(context.observation))

    def lookup(feature) -> GroundedKeypoint:
        name = str(feature)
        if name in keypoints:
            return keypoints[name]
        raise GroundingError(f"depends on {name}, which could not be grounded")

    grounder = AxisGrounder(lookup, context.view, context.scene, known=axes)
    for feature in closure:
        name = str(feature)
        if is_keypoint(feature) or name in axes:  # type: ignore[arg-type]
            continue
        try:
            axes[name] = grounder.ground(feature)  # type: ignore[arg-type]
        except Gta2Error as exc:
            if fallback is not None and name in fallback.axes:
                axes[name] = kept_value(
                    fallback.axes[name], f"not found again ({exc.message}): kept"
                )
            else:
                errors[name] = exc.message
    if errors:
        listed = "; ".join(f"{name}: {reason}" for name, reason in errors.items())
        raise GroundingError(
            f"could not ground {len(errors)} feature(s): {listed}",
            hint="fix the feature names in the lifted skill, or correct the grounding with "
            "'gta2 edit RUN --stage grounding <feature>=x,y,z'",
            cause="lifted_skill",
        )
    names = {str(f) for f in closure}
    grounding = Grounding(
        keypoints={k: v for k, v in keypoints.items() if k in names},
        axes={k: v for k, v in axes.items() if k in names},
    )
    return GroundingResult(
        grounding, provider=located.provider, model=located.model, calls=located.calls
    )
