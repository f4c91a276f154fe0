"""The program's feature table: every feature a skill reads, with its grounded value.

Rules, by each feature kind's role (:mod:`common.lib.control.features.base`):

* every feature a controller reads is in the table, and so is every input of a derived
  feature (``along``'s keypoints, ``crossprod``'s axes, the axis under ``-a``), because the
  executor recomputes derived features every tick;
* robot-state and fixed features (``eef_tcp``, ``eef_x|y|z``, ``world_x|y|z``) carry no value
  (the robot state and the base frame give them);
* grounded features (object keypoints, ``surface_normal``, ``edge_tangent``) take their value
  from the grounding — a missing one is an error that names every missing feature and lists
  the grounded ones; axes must be unit vectors, positions finite;
* derived axes get the value their kind derives from their inputs when those are fixed (a
  degenerate one — coinciding points, parallel axes — is an error), else no value;
* the ``object`` of a grounded axis is its grounding's object, else its anchor keypoint's.

Values are rounded (:data:`services.compiler.parameters.DECIMALS`); keys are sorted.
"""

from __future__ import annotations

import math

import numpy as np

from common.contracts.errors import ValidationFailedError
from common.contracts.features import FeatureBase, is_keypoint
from common.contracts.grounding import Grounding
from common.contracts.program import ProgramFeature
from common.contracts.skill import LiftedSkill
from services.compiler.parameters import rounded

UNIT_TOLERANCE = 1e-3
"""An axis is a unit vector when | |v| − 1 | ≤ this."""


def required_features(lifted: LiftedSkill) -> list[FeatureBase]:
    """Every feature read by the skill plus the inputs of derived ones, sorted by text."""
    found: dict[str, FeatureBase] = {}
    pending = list(lifted.features())
    while pending:
        feature = pending.pop()
        if str(feature) not in found:
            found[str(feature)] = feature
            pending.extend(feature.inputs())
    return [found[text] for text in sorted(found)]


def _vec(values: tuple[float, float, float]) -> tuple[float, float, float]:
    x, y, z = rounded(tuple(float(v) for v in values))
    return (x, y, z)


def _grounded_entry(feature: FeatureBase, grounding: Grounding) -> ProgramFeature | None:
    text = str(feature)
    if is_keypoint(feature):
        keypoint = grounding.keypoints.get(text)
        if keypoint is None:
            return None
        if not all(math.isfinite(c) for c in keypoint.position):
            raise ValidationFailedError(
                f"keypoint {text}: position {keypoint.position} is not finite"
            )
        return ProgramFeature(
            definition=text, value=_vec(keypoint.position), object=keypoint.object
        )
    axis = grounding.axes.get(text)
    if axis is None:
        return None
    norm = float(np.linalg.norm(axis.vector))
    if not math.isfinite(norm) or abs(norm - 1.0) > UNIT_TOLERANCE:
        raise ValidationFailedError(
            f"axis {text}: vector {tuple(axis.vector)} has norm {norm:.4f}; axes must be unit "
            "vectors"
        )
    owner = axis.object
    anchor = feature.anchor()
    if owner is None and anchor is not None:
        at = grounding.keypoints.get(str(anchor))
        owner = at.object if at is not None else None
    return ProgramFeature(definition=text, value=_vec(axis.vector), object=owner)


def _derived_value(
    feature: FeatureBase, table: dict[str, ProgramFeature]
) -> tuple[float, float, float] | None:
    def value(f: FeatureBase) -> np.ndarray | None:
        constant = f.constant()
        if constant is not None:
            return constant
        entry = table.get(str(f))
        return None if entry is None or entry.value is None else np.array(entry.value)

    inputs = [value(f) for f in feature.inputs()]
    if any(v is None for v in inputs):
        return None
    return _vec(tuple(feature.derive(*inputs)))  # type: ignore[arg-type]


def build_feature_table(lifted: LiftedSkill, grounding: Grounding) -> dict[str, ProgramFeature]:
    """The sorted feature table of a skill under a grounding (see the module docstring)."""
    features = required_features(lifted)
    table: dict[str, ProgramFeature] = {}
    missing: list[str] = []
    for feature in features:
        text = str(feature)
        if feature.role in ("robot", "fixed"):
            table[text] = ProgramFeature(definition=text)
        elif feature.role == "grounded":
            entry = _grounded_entry(feature, grounding)
            if entry is None:
                missing.append(text)
            else:
                table[text] = entry
    if missing:
        grounded = sorted(set(grounding.keypoints) | set(grounding.axes))
        raise ValidationFailedError(
            "features not in the grounding: "
            + ", ".join(missing)
            + "; grounded: "
            + (", ".join(grounded) or "nothing")
        )
    # Derived features after their inputs: inputs of a derived feature are shorter texts.
    for feature in sorted(
        (f for f in features if f.role == "derived"),
        key=lambda f: (len(str(f)), str(f)),
    ):
        table[str(feature)] = ProgramFeature(
            definition=str(feature), value=_derived_value(feature, table)
        )
    return {text: table[text] for text in sorted(table)}
