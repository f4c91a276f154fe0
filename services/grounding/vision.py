"""The Vision Module without the bus: backend choice and targeted feedback (DESIGN §2).

* no feedback, or ``retry``: ground the skill's features from scratch;
* ``edit``: apply the structured edit to the previous grounding
  (:func:`common.lib.edits.apply_edit`), nothing is recomputed;
* ``text``: the geometric backend applies the phrases of :mod:`services.grounding.feedback`
  to the previous grounding (recomputing only what they touch); the VLM backend asks its
  provider again with the previous answer and the text.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass

import numpy as np

from common.contracts.artifact import Feedback
from common.contracts.errors import ConfigError, GroundingError
from common.contracts.features import Along, CrossProd, Negated, ObjectKeypoint, parse_feature
from common.contracts.grounding import Evidence, GroundedKeypoint, Grounding
from common.contracts.observation import Observation
from common.contracts.skill import Goal, LiftedSkill
from common.lib.edits import apply_edit
from common.lib.perception.keypoint_names import KeypointName
from common.lib.perception.labels import other_label
from common.lib.perception.registration import Motion
from common.lib.providers.base import Provider
from common.runtime.settings import GroundingSettings
from services.grounding.feedback import Shift, UseOther, parse_feedback, shifted
from services.grounding.goals import goal_holds
from services.grounding.grounder import (
    GeometricLocator,
    GroundingContext,
    GroundingResult,
    KeypointLocator,
    feature_closure,
    ground_features,
    kept_value,
)
from services.grounding.pointing import PointingLocator
from services.grounding.tracking import Track, object_kind, support_motion, track_objects


@dataclass
class VisionModule:
    """Grounds lifted skills against observations with the configured backend."""

    settings: GroundingSettings
    provider: Provider | None = None

    def __post_init__(self) -> None:
        if self.settings.backend == "vlm" and self.provider is None:
            raise ConfigError(
                "grounding backend 'vlm' needs a pointing provider",
                hint="set grounding.pointing.provider (GTA2_GROUNDING__POINTING__PROVIDER)",
            )

    @property
    def backend(self) -> str:
        return self.settings.backend

    def locator(self, feedback: str | None = None, previous: Grounding | None = None):
        """The keypoint locator of the configured backend."""
        if self.settings.backend == "geometric":
            return GeometricLocator()
        assert self.provider is not None
        return PointingLocator(
            self.provider,
            marks=self.settings.marks,
            window_px=self.settings.window_px,
            snap_radius_px=self.settings.snap_radius_px,
            feedback=feedback,
            previous=previous,
        )

    def ground(
        self,
        lifted: LiftedSkill,
        observation: Observation | GroundingContext,
        *,
        feedback: Feedback | None = None,
        previous: Grounding | None = None,
    ) -> GroundingResult:
        """The grounding of ``lifted`` in ``observation`` after ``feedback`` (if any)."""
        context = (
            observation
            if isinstance(observation, GroundingContext)
            else GroundingContext(observation)
        )
        features = lifted.features()
        if feedback is None or feedback.retry:
            return ground_features(features, context, self.locator())
        if feedback.edit:
            base = previous or ground_features(features, context, self.locator()).grounding
            edited = apply_edit(base, feedback.edit)
            assert isinstance(edited, Grounding)
            return GroundingResult(edited, provider="edit", model="structured edit")
        text = feedback.text or ""
        if self.settings.backend == "vlm":
            return ground_features(features, context, self.locator(text, previous))
        base = previous or ground_features(features, context, self.locator()).grounding
        return apply_text(lifted, context, base, text, self.locator())

    def reground(
        self,
        lifted: LiftedSkill,
        context: GroundingContext,
        previous: Grounding,
        features: list[str],
        *,
        keep_objects: list[str],
        made_from: int,
        view: Callable[[int], GroundingContext],
        names: GroundingContext,
        goals: Mapping[str, Goal] | None = None,
        watch: Collection[str] = (),
    ) -> GroundingResult:
        """``previous`` (made from observation version ``made_from``; ``view`` gives the
        context of a version; ``names``: the view whose labels the skill's keypoint names
        were first grounded on) updated from a re-observation (``context``) while the
        program runs.

        ``features`` and everything they are computed from are grounded anew, except the
        features of ``keep_objects`` (held ones) and those of the steps already run, which
        keep their ``previous`` values. Each object keeps its identity under the label the
        re-observation gives it, and one hidden where it was keeps its values — both judged
        against the view its values were measured in (:mod:`services.grounding.tracking`);
        a feature of a seen object that cannot be grounded again keeps its value too, while
        one of an object no longer found is a GroundingError. A renewed value closer to its
        previous one than the settings' deadband (the re-observation's own noise) keeps the
        previous one, so that a still object does not jitter between re-groundings. A kept
        value's evidence names the observation it was measured in.

        ``goals`` (remaining subtask → its goal, objects named as in ``names``): those the
        re-observation shows already hold are listed in the result's ``goals_met``
        (:mod:`services.grounding.goals`). The keypoints of the objects in ``watch`` (every
        goal's, labelled as in ``names``) are grounded anew too, so that each is last seen
        recently: a view of one done with long ago would lend its label to another.
        """
        needed = renewed_features(previous, features, set(keep_objects))
        # the objects goals name are followed even once their steps are done, so that the
        # last view of each is recent (a piece swept in is seen in the dustpan, not where
        # it lay before its stroke)
        origins = _origins(previous, names)
        watched = set(watch)
        followed = [name for name, label in origins.items() if label in watched]
        renew = needed | renewed_features(previous, followed, set(keep_objects))
        owners = _owners(previous)
        measured = _measured_in(previous, made_from)
        objects = {
            (measured[name], owner): (view(measured[name]).scene, owner)
            for name in renew
            if (owner := owners.get(name))
        }
        # every object seen before takes part in the assignment, so that a goal's piece is
        # not given the label of another of its kind that is done with (in the dustpan)
        last_seen = _last_seen(previous, origins, measured, set(keep_objects))
        objects.update({key: (view(key[0]).scene, key[1]) for key in last_seen.values()})
        tracks = track_objects(objects, context.scene)
        met = _goals_met(goals or {}, context, last_seen, tracks, objects)
        kept: dict[str, str] = {}
        supports: dict[str, Motion | None] = {}  # owner → its support's motion
        carried_along: dict[str, Motion] = {}  # hidden values that move with their support
        seen: set[str] = set()
        for name in sorted(renew):
            track = tracks.get((measured.get(name, made_from), owners.get(name) or ""))
            if track is None:
                continue
            if track.lost and name not in needed:
                kept[name] = "gone from view, and no remaining step needs it: kept"
                continue
            if track.lost:
                raise GroundingError(
                    f"{owners[name]} is no longer in view: nothing of its kind is seen and "
                    f"its place is empty ({track.left_share:.0%} of it left)",
                    hint="put it back in the cell and retry the execution",
                )
            if track.hidden:
                owner = owners[name]
                if owner not in supports:
                    before = view(measured.get(name, made_from)).scene
                    supports[owner] = support_motion(before, owner, context.scene, keep_objects)
                if supports[owner] is not None:
                    carried_along[name] = supports[owner]
                kept[name] = track.note() + (
                    ", moved with what it lies on" if supports[owner] else ""
                )
            elif track.label is None:
                kept[name] = "not found in the re-observation: kept"
            else:
                seen.add(name)
                if name in previous.keypoints:
                    found = names.split(parse_feature(name))  # type: ignore[arg-type]
                    context.splits[name] = KeypointName(
                        found.name, track.label, found.object_words, found.part_words
                    )
        renew -= set(kept)

        def carried(values: dict, wanted) -> dict:
            return {
                k: kept_value(_moved(v, carried_along.get(k)), kept[k]) if k in kept else v
                for k, v in values.items()
                if wanted(k)
            }

        known = Grounding(
            keypoints=carried(previous.keypoints, lambda k: k not in renew),
            axes=carried(previous.axes, lambda k: k not in renew),
        )
        fallback = Grounding(
            keypoints=carried(previous.keypoints, lambda k: k in seen),
            axes=carried(previous.axes, lambda k: k in seen),
        )
        result = ground_features(
            lifted.features(), context, self.locator(), known=known, fallback=fallback
        )
        updated = _consistent(
            result.grounding,
            previous,
            renew,
            lambda name: tracks.get((measured.get(name, made_from), owners.get(name) or "")),
        )
        updated = _within_deadband(updated, previous, renew, self.settings)
        # what is derived from the values now settled is derived again
        measured_now = Grounding(
            keypoints=updated.keypoints,
            axes={k: v for k, v in updated.axes.items() if v.evidence.method != "derived"},
        )
        updated = ground_features(
            lifted.features(), context, self.locator(), known=measured_now
        ).grounding
        updated = _provenance_of_kept(updated, previous, measured)
        return GroundingResult(
            updated.model_copy(update={"goals_met": met}),
            provider=result.provider,
            model=result.model,
            calls=result.calls,
        )


SUPPORT_DROP = 0.25
"""A re-grounded axis measured on fewer than this share of its first points keeps its value:
the surface it was fitted on is mostly hidden (a board under the eraser's arm)."""


def _consistent(
    grounding: Grounding,
    previous: Grounding,
    renewed: set[str],
    track_of: Callable[[str], Track | None],
) -> Grounding:
    """Renewed values the re-observation does not support give way: a value its object's
    motion does not explain takes the motion's (:class:`~services.grounding.tracking.Track`),
    an axis fitted on a small share of its earlier points keeps its value."""
    keypoints = dict(grounding.keypoints)
    for name in renewed & set(keypoints) & set(previous.keypoints):
        old, new = previous.keypoints[name], keypoints[name]
        track = track_of(name)
        if track is None or new.position == old.position:
            continue
        expected = track.expected_point(np.asarray(old.position), np.asarray(new.position))
        if expected is not None:
            miss = np.linalg.norm(np.subtract(new.position, expected)) * 100
            keypoints[name] = kept_value(
                old.model_copy(update={"position": tuple(float(c) for c in expected)}),
                f"re-observed {miss:.1f} cm from where its object's motion puts it: moved "
                "with the object",
            )
    axes = dict(grounding.axes)
    for name in renewed & set(axes) & set(previous.axes):
        old_axis, new_axis = previous.axes[name], axes[name]
        if new_axis.vector == old_axis.vector:
            continue
        support, before = new_axis.evidence.n_points, old_axis.evidence.n_points
        track = track_of(name)
        expected = (
            track.expected_axis(np.asarray(old_axis.vector), np.asarray(new_axis.vector))
            if track is not None
            else None
        )
        if expected is not None:
            axes[name] = kept_value(
                old_axis.model_copy(update={"vector": tuple(float(c) for c in expected)}),
                "re-observed turned from where its object's motion puts it: turned with it",
            )
        elif 0 < support < SUPPORT_DROP * before:
            axes[name] = kept_value(
                old_axis, f"re-observed on {support} points, {before} before: kept"
            )
    return Grounding(keypoints=keypoints, axes=axes)


def _origins(previous: Grounding, names: GroundingContext) -> dict[str, str]:
    """Each object keypoint of ``previous`` → the label of its object as ``names`` gives it
    (the labels the decomposition and its goals use)."""
    origins: dict[str, str] = {}
    for name, keypoint in previous.keypoints.items():
        feature = parse_feature(name)
        if keypoint.object is not None and isinstance(feature, ObjectKeypoint):
            origins[name] = names.split(feature).label
    return origins


def _last_seen(
    previous: Grounding, origins: dict[str, str], measured: dict[str, int], held: set[str]
) -> dict[str, tuple[int, str]]:
    """Each object a keypoint lies on (labelled as in ``origins``) → the view it was last
    measured in and its label there: that of its keypoints measured last. Held objects are
    left out."""
    found: dict[str, tuple[int, str]] = {}
    for name, label in origins.items():
        keypoint = previous.keypoints[name]
        if keypoint.object in held:
            continue
        key = (measured[name], keypoint.object)
        if key[0] >= found.get(label, (0, ""))[0]:
            found[label] = key
    return found


def _moved(value, motion: Motion | None):
    """A keypoint or axis carried by ``motion`` (unchanged without one)."""
    if motion is None:
        return value
    if isinstance(value, GroundedKeypoint):
        position = motion.point(np.asarray(value.position))
        return value.model_copy(update={"position": tuple(float(c) for c in position)})
    vector = motion.direction(np.asarray(value.vector))
    return value.model_copy(update={"vector": tuple(float(c) for c in vector)})


def _goals_met(
    goals: Mapping[str, Goal],
    context: GroundingContext,
    last_seen: dict[str, tuple[int, str]],
    tracks: Mapping,
    objects: Mapping,
) -> list[str]:
    """The subtasks of ``goals`` whose goal holds in ``context``, each object found where
    its track puts it (not at all when the match is ambiguous), the place's size as last
    measured (:func:`services.grounding.goals.goal_holds`)."""
    wanted = {label for goal in goals.values() for label in (goal.object, goal.place)}
    keys = {label: key for label, key in last_seen.items() if label in wanted}
    now = {
        label: tracks[key].label if _unambiguous(key, last_seen, tracks) else None
        for label, key in keys.items()
    }
    earlier = {label: objects[key] for label, key in keys.items()}
    return [
        subtask for subtask, goal in goals.items() if goal_holds(context.scene, goal, now, earlier)
    ]


def _unambiguous(
    key: tuple[int, str], last_seen: dict[str, tuple[int, str]], tracks: Mapping
) -> bool:
    """Whether the label ``key``'s object was given is surely its own: no other object of
    its kind, last seen in an older view, went unfound. Such a one (under the brush, say)
    may be the one seen, where its older view put it farther away; one last seen as
    recently lost out to this one in the assignment by distance."""
    kind = object_kind(key[1])
    return not any(
        tracks[other].label is None and other[0] < key[0]
        for other in last_seen.values()
        if other != key and object_kind(other[1]) == kind
    )


def _measured_in(grounding: Grounding, made_from: int) -> dict[str, int]:
    """Feature text → the observation version its value was measured in."""
    values = [*grounding.keypoints.items(), *grounding.axes.items()]
    return {k: v.evidence.observation or made_from for k, v in values}


def _provenance_of_kept(
    grounding: Grounding, previous: Grounding, measured: dict[str, int]
) -> Grounding:
    """``grounding`` with each value naming the observation it was measured in: one kept
    from ``previous`` its earlier one, the others none (this re-observation)."""

    def named(name: str, value, old):
        if old is None or old.evidence.method in ("robot_state", "fixed"):
            return value
        if getattr(value, "position", None) != getattr(old, "position", None) or getattr(
            value, "vector", None
        ) != getattr(old, "vector", None):
            update: dict = {"observation": None}  # as of this re-observation
        else:
            update = {"observation": measured[name]}
        return value.model_copy(update={"evidence": value.evidence.model_copy(update=update)})

    return Grounding(
        keypoints={
            k: named(k, v, previous.keypoints.get(k)) for k, v in grounding.keypoints.items()
        },
        axes={k: named(k, v, previous.axes.get(k)) for k, v in grounding.axes.items()},
    )


def _owners(grounding: Grounding) -> dict[str, str | None]:
    """Feature text → the object it lies on."""
    owners = {k: v.object for k, v in grounding.keypoints.items()}
    return owners | {k: v.object for k, v in grounding.axes.items()}


def renewed_features(previous: Grounding, features: list[str], keep: set[str]) -> set[str]:
    """The canonical texts a re-grounding computes anew: ``features`` and their inputs,
    minus those on a kept object (an axis whose keypoints are all kept is kept too)."""
    owners = _owners(previous)
    renew: set[str] = set()
    for feature in feature_closure(parse_feature(text) for text in features):
        name = str(feature)
        if feature.role in ("robot", "fixed") or owners.get(name) in keep:
            continue  # the robot's own and the world's are read live; held ones follow it
        inputs = {str(k) for k in feature.keypoints()} - {name}
        if inputs and all(owners.get(k) in keep for k in inputs):
            continue
        renew.add(name)
    return renew


def _within_deadband(
    grounding: Grounding, previous: Grounding, renewed: set[str], settings: GroundingSettings
) -> Grounding:
    keypoints = dict(grounding.keypoints)
    for name in renewed & set(keypoints) & set(previous.keypoints):
        old, new = previous.keypoints[name], keypoints[name]
        moved = float(np.linalg.norm(np.subtract(new.position, old.position)))
        if moved < settings.reground_deadband_m:
            keypoints[name] = kept_value(old, f"re-observed {moved * 1000:.0f} mm away: kept")
    axes = dict(grounding.axes)
    for name in renewed & set(axes) & set(previous.axes):
        old_axis, new_axis = previous.axes[name], axes[name]
        cosine = float(np.clip(np.dot(new_axis.vector, old_axis.vector), -1.0, 1.0))
        turned = float(np.degrees(np.arccos(cosine)))
        if turned < settings.reground_deadband_deg:
            axes[name] = kept_value(old_axis, f"re-observed {turned:.1f}° away: kept")
    return Grounding(keypoints=keypoints, axes=axes)


def _dependents(lifted: LiftedSkill, keypoints: set[str], derived_only: bool) -> set[str]:
    """Axis texts that depend on any of ``keypoints`` (only along/crossprod/-a if asked)."""
    out = set()
    for feature in feature_closure(lifted.features()):
        if derived_only and not isinstance(feature, Along | CrossProd | Negated):
            continue
        if {str(k) for k in feature.keypoints()} & keypoints and str(feature) not in keypoints:
            out.add(str(feature))
    return out


def apply_text(
    lifted: LiftedSkill,
    context: GroundingContext,
    previous: Grounding,
    text: str,
    locator: KeypointLocator,
) -> GroundingResult:
    """Apply geometric text feedback to ``previous``; only what it touches is recomputed."""
    corrections = parse_feedback(text)
    keypoints = dict(previous.keypoints)
    changed: set[str] = set()
    for correction in corrections:
        if isinstance(correction, UseOther):
            current = {kp.object for kp in keypoints.values() if kp.object}
            used, other = other_label(correction.phrase, current, context.labels)
            moved = {name for name, kp in keypoints.items() if kp.object == used}
            context.overrides.update(dict.fromkeys(moved, other))
            for name in moved:
                del keypoints[name]
            changed |= moved
            continue
        assert isinstance(correction, Shift)
        name = str(parse_feature(correction.keypoint))
        if name not in keypoints:
            raise GroundingError(
                f"feedback {correction.text!r}: {name} is not in the grounding; grounded: "
                + ", ".join(sorted(keypoints))
            )
        old = keypoints[name]
        new_position = shifted(old.position, correction)
        keypoints[name] = GroundedKeypoint(
            position=new_position,
            object=old.object,
            evidence=Evidence(
                method="edit",
                pixel=context.pixel_of(new_position),  # type: ignore[arg-type]
                segment_id=old.evidence.segment_id,
                segment_label=old.evidence.segment_label,
                n_points=old.evidence.n_points,
                note=f"moved by feedback {correction.text!r} from "
                + ", ".join(f"{c:.3f}" for c in old.position),
            ),
        )
        changed.add(name)
    relocated = {n for n in changed if n not in keypoints}
    stale = _dependents(lifted, changed - relocated, True) | _dependents(lifted, relocated, False)
    known = Grounding(
        keypoints=keypoints,
        axes={k: v for k, v in previous.axes.items() if k not in stale},
    )
    result = ground_features(lifted.features(), context, locator, known=known)
    result.provider, result.model = "geometric", "text feedback"
    return result
