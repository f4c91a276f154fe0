"""Structured edits: a person's direct correction of one stage's output, with no agent.

``gta2 edit RUN --stage S key=value …`` sends ``Feedback.edit = {key: value}``; the service of
stage S applies it to its latest output with :func:`apply_edit` and commits the result as a
new version. Keys:

* a dotted path into the artifact's JSON form, for any stage:
  ``subtasks.1.description="grasp the cup by its handle"``,
  ``steps.3.controllers.0.offset=0.12``;
* for ``parameters``, a placeholder name: ``hover_height=0.2`` (a bare number is in the SI
  unit of the parameter's quantity: m, N, rad, s, m/s; or give a unit: ``hover_height=20 cm``,
  ``offsets=[[0,0,0.1],[0,0.05,0.1]] m``);
* for ``grounding``, a feature name: ``ball_body_center=0.52,-0.10,0.035`` (m, base frame) or
  ``surface_normal(board_surface_center)=0,0,1`` (normalised).

Values are JSON where they parse as JSON, text otherwise. The edited content is validated by
its schema; an invalid edit is an error that names the key.
"""

from __future__ import annotations

import json
import math
from typing import Any

from pydantic import ValidationError

from common.contracts.base import Model
from common.contracts.errors import ValidationFailedError, did_you_mean
from common.contracts.features import is_keypoint, parse_feature
from common.contracts.grounding import Evidence, GroundedAxis, GroundedKeypoint, Grounding
from common.contracts.skill import LiftedSkill, ParameterAssignment, ParameterValue
from common.contracts.units import SI_UNITS, split_unit


def parse_value(text: str) -> Any:
    """JSON if it parses (numbers, lists, quoted strings, true/false), else the raw text."""
    try:
        return json.loads(text)
    except (json.JSONDecodeError, ValueError):
        return text


def _set_path(data: Any, path: str, value: Any) -> None:
    parts = path.split(".")
    node = data
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        where = ".".join(parts[: depth + 1])
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise ValidationFailedError(
                    f"edit {path!r}: {where} is not an index of a list of {len(node)}"
                )
            if last:
                node[int(part)] = value
            else:
                node = node[int(part)]
        elif isinstance(node, dict):
            if part not in node and not last:
                raise ValidationFailedError(
                    f"edit {path!r}: no field {where!r}" + did_you_mean(part, node)
                )
            if last:
                node[part] = value
            else:
                node = node[part]
        else:
            raise ValidationFailedError(f"edit {path!r}: {where} is a value, not a container")


def _parameter_value(
    name: str, text: str, lifted: LiftedSkill | None, previous: ParameterValue | None
) -> ParameterValue:
    with_unit = split_unit(text)
    if with_unit is not None:
        value, unit = with_unit
        return ParameterValue(value=parse_value(value), unit=unit, rationale="edited by hand")
    spec = lifted.spec(name) if lifted is not None else None
    if spec is not None:
        unit = SI_UNITS[spec.quantity]
    elif previous is not None:
        unit = previous.unit
    else:
        raise ValidationFailedError(
            f"edit {name!r}: give a unit (e.g. '{text} m'); the skill does not declare {name}"
        )
    return ParameterValue(value=parse_value(text), unit=unit, rationale="edited by hand")


def _edit_parameters(
    content: ParameterAssignment, key: str, text: str, lifted: LiftedSkill | None
) -> ParameterAssignment:
    name = key.lstrip("$")
    known = set(content.values) | ({p.name for p in lifted.parameters} if lifted else set())
    if name not in known:
        raise ValidationFailedError(f"edit: unknown parameter {name!r}" + did_you_mean(name, known))
    values = dict(content.values)
    values[name] = _parameter_value(name, text, lifted, content.values.get(name))
    return content.model_copy(update={"values": values})


def _vector(key: str, text: str) -> tuple[float, float, float]:
    value = parse_value(text if text.strip().startswith("[") else f"[{text}]")
    if not (
        isinstance(value, list)
        and len(value) == 3
        and all(isinstance(v, int | float) for v in value)
    ):
        raise ValidationFailedError(f"edit {key!r}: expected three numbers 'x,y,z', got {text!r}")
    return (float(value[0]), float(value[1]), float(value[2]))


def _edit_grounding(content: Grounding, key: str, text: str) -> Grounding:
    feature = parse_feature(key)
    name = str(feature)
    vector = _vector(key, text)
    evidence = Evidence(method="edit", note=f"set by hand to {text}")
    if is_keypoint(feature):
        previous = content.keypoints.get(name)
        keypoints = dict(content.keypoints)
        keypoints[name] = GroundedKeypoint(
            position=vector, object=previous.object if previous else None, evidence=evidence
        )
        return content.model_copy(update={"keypoints": keypoints})
    norm = math.sqrt(sum(c * c for c in vector))
    if norm < 1e-9:
        raise ValidationFailedError(f"edit {key!r}: an axis cannot be the zero vector")
    previous_axis = content.axes.get(name)
    axes = dict(content.axes)
    axes[name] = GroundedAxis(
        vector=tuple(c / norm for c in vector),  # type: ignore[arg-type]
        object=previous_axis.object if previous_axis else None,
        evidence=evidence,
    )
    return content.model_copy(update={"axes": axes})


def apply_edit(content: Model, edit: dict[str, str], *, lifted: LiftedSkill | None = None) -> Model:
    """Apply every ``key=value`` of ``edit`` to ``content``; returns a validated new model.

    ``lifted`` (for parameters) supplies the declared quantities for bare numbers.
    """
    if not edit:
        raise ValidationFailedError("an edit needs at least one key=value")
    result = content
    for key, text in edit.items():
        if "." not in key and isinstance(result, ParameterAssignment):
            result = _edit_parameters(result, key, text, lifted)
            continue
        if isinstance(result, Grounding) and ("(" in key or "." not in key):
            result = _edit_grounding(result, key, text)
            continue
        data = result.model_dump(mode="json")
        _set_path(data, key, parse_value(text))
        try:
            result = type(result).model_validate(data)
        except ValidationError as exc:
            raise ValidationFailedError(
                f"edit {key}={text!r} makes the {type(result).__name__} invalid: {exc}"
            ) from exc
    return result
