"""The Vision Module without the bus: backend choice and targeted feedback (DESIGN §2).

* no feedback, or ``retry``: ground the skill's features from scratch;
* ``edit``: apply the structured edit to the previous grounding
  (:func:`common.lib.edits.apply_edit`), nothing is recomputed;
* ``text``: the geometric backend applies the phrases of :mod:`services.grounding.feedback`
  to the previous grounding (recomputing only what they touch); the VLM backend asks its
  provider again with the previous answer and the text.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from common.contracts.artifact import Feedback
from common.contracts.errors import ConfigError, GroundingError
from common.contracts.features import Along, CrossProd, Negated, parse_feature
from common.contracts.grounding import Evidence, GroundedKeypoint, Grounding
from common.contracts.observation import Observation
from common.contracts.skill import LiftedSkill
from common.lib.edits import apply_edit
from common.lib.perception.labels import other_label
from common.lib.providers.base import Provider
from common.runtime.settings import GroundingSettings
from services.grounding.feedback import Shift, UseOther, parse_feedback, shifted
from services.grounding.grounder import (
    GeometricLocator,
    GroundingContext,
    GroundingResult,
    KeypointLocator,
    feature_closure,
    ground_features,
)
from services.grounding.pointing import PointingLocator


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
        keep_objects: list[str],
    ) -> GroundingResult:
        """``previous`` updated from a re-observation (``context``) while the program runs.

        ``features`` and everything they are computed from are grounded anew, except the
        features of ``keep_objects`` (held ones) and those of the steps already run, which
        keep their ``previous`` values. A renewed value closer to its previous one than the
        settings' deadband (the re-observation's own noise) keeps the previous one, so that
        a still object does not jitter between re-groundings.
        """
        renew = renewed_features(previous, features, set(keep_objects))
        known = Grounding(
            keypoints={k: v for k, v in previous.keypoints.items() if k not in renew},
            axes={k: v for k, v in previous.axes.items() if k not in renew},
        )
        result = ground_features(lifted.features(), context, self.locator(), known=known)
        return GroundingResult(
            _within_deadband(result.grounding, previous, renew, self.settings),
            provider=result.provider,
            model=result.model,
            calls=result.calls,
        )


def renewed_features(previous: Grounding, features: list[str], keep: set[str]) -> set[str]:
    """The canonical texts a re-grounding computes anew: ``features`` and their inputs,
    minus those on a kept object (an axis whose keypoints are all kept is kept too)."""
    owners = {k: v.object for k, v in previous.keypoints.items()}
    owners |= {k: v.object for k, v in previous.axes.items()}
    renew: set[str] = set()
    for feature in feature_closure(parse_feature(text) for text in features):
        name = str(feature)
        if owners.get(name) in keep:
            continue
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
            keypoints[name] = _kept(old, f"re-observed {moved * 1000:.0f} mm away: kept")
    axes = dict(grounding.axes)
    for name in renewed & set(axes) & set(previous.axes):
        old_axis, new_axis = previous.axes[name], axes[name]
        cosine = float(np.clip(np.dot(new_axis.vector, old_axis.vector), -1.0, 1.0))
        turned = float(np.degrees(np.arccos(cosine)))
        if turned < settings.reground_deadband_deg:
            axes[name] = _kept(old_axis, f"re-observed {turned:.1f}° away: kept")
    return Grounding(keypoints=keypoints, axes=axes)


def _kept(value, note: str):
    evidence = value.evidence.model_copy(
        update={"note": "; ".join(n for n in (value.evidence.note, note) if n)}
    )
    return value.model_copy(update={"evidence": evidence})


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
