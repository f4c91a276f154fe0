"""Decomposition, lifted skill, parameters: the outputs of the three language agents.

* :class:`Decomposition` — the Task Decomposer's ordered subtasks ``q_1..q_T``.
* :class:`LiftedSkill` — the Skill Generator's per-subtask, priority-ordered controllers over
  feature *definitions*, with declared parameter placeholders.
* :class:`ParameterAssignment` — the Parameter Setter's value (with unit) for every placeholder.
"""

from __future__ import annotations

import re
from typing import Literal

from pydantic import Field, field_validator, model_validator

from common.contracts.base import Model
from common.contracts.controllers import Controller, ScalarParam, is_placeholder, placeholder_name
from common.contracts.features import FeatureBase

_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


class Goal(Model):
    """A state of the world a subtask works toward, as a view can show it: ``object`` (a
    label of the scene) ``relation`` ``place``. ``inside``: all of the object within the
    place's opening, below its rim, and not held."""

    relation: Literal["inside"] = Field(description="how the object stands to the place")
    object: str = Field(min_length=1, description="label of the object, e.g. 'ball'")
    place: str = Field(min_length=1, description="label of the place, e.g. 'basket'")


class Subtask(Model):
    """One semantic phase of the task, with no controller detail."""

    name: str = Field(description="short snake_case name, e.g. 'approach_ball'")
    description: str = Field(description="one sentence saying what this phase achieves")
    goal: Goal | None = Field(
        default=None,
        description="the state this subtask works toward; when a re-observation while the "
        "program runs shows it already holds, the subtask is skipped (e.g. a trash piece an "
        "earlier stroke pushed into the dustpan). Leave out for subtasks that must run anyway",
    )

    @field_validator("name")
    @classmethod
    def _snake_case(cls, value: str) -> str:
        value = value.strip().lower().replace(" ", "_").replace("-", "_")
        if not _NAME.match(value):
            raise ValueError(f"subtask name {value!r} must be snake_case letters/digits")
        return value


class Decomposition(Model):
    """Ordered subtasks produced by the Task Decomposer."""

    kind: Literal["decomposition"] = "decomposition"
    subtasks: list[Subtask] = Field(min_length=1)
    rationale: str = ""

    @model_validator(mode="after")
    def _unique_names(self) -> Decomposition:
        names = [s.name for s in self.subtasks]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"subtask names must be unique; repeated: {', '.join(duplicates)}")
        return self

    def summary(self, detail: bool = False) -> str:
        """The subtask names in order; ``detail``: one numbered line each, with its description."""
        if not detail:
            return " → ".join(s.name for s in self.subtasks)
        return "\n".join(f"{i}. {s.name}: {s.description}" for i, s in enumerate(self.subtasks, 1))


Quantity = Literal["length", "force", "angle", "time", "fraction", "speed", "count"]
"""The physical quantity of a parameter; fixes which units its value may use."""

Shape = Literal["scalar", "vector3", "scalar_list", "vector3_list", "letter"]
"""The shape of a parameter's value."""


class ParameterSpec(Model):
    """A placeholder declared by the Skill Generator for the Parameter Setter to fill."""

    name: str = Field(description="placeholder name without '$', snake_case")
    quantity: Quantity
    shape: Shape = "scalar"
    description: str = ""

    @field_validator("name")
    @classmethod
    def _snake_case(cls, value: str) -> str:
        value = value.lstrip("$")
        if not _NAME.match(value):
            raise ValueError(f"parameter name {value!r} must be snake_case letters/digits")
        return value


class LiftedStep(Model):
    """One skill step: the controllers realising one subtask, highest priority first.

    ``duration`` (s) is the nominal length of the step: trajectories are timed over it and
    normalised subtask time is elapsed / duration. ``speed`` (m/s) caps the TCP speed in this
    step. Either may be a placeholder or omitted (the compiler then picks a default).
    """

    subtask: str = Field(description="name of the subtask this step realises")
    controllers: list[Controller] = Field(min_length=1)
    duration: ScalarParam | None = None
    speed: ScalarParam | None = None

    def placeholders(self) -> tuple[str, ...]:
        """Every placeholder name used in this step, in order of appearance, unique."""
        names: list[str] = []
        for controller in self.controllers:
            names.extend(controller.placeholders())
        names.extend(placeholder_name(v) for v in (self.duration, self.speed) if is_placeholder(v))
        return tuple(dict.fromkeys(names))

    def features(self) -> tuple[FeatureBase, ...]:
        """Every feature definition read by this step's controllers, unique, in order."""
        return tuple(dict.fromkeys(f for c in self.controllers for f in c.features()))


class LiftedSkill(Model):
    """The Skill Generator's output: one step per subtask, in temporal order."""

    kind: Literal["lifted_skill"] = "lifted_skill"
    steps: list[LiftedStep] = Field(min_length=1)
    parameters: list[ParameterSpec] = Field(default_factory=list)

    @model_validator(mode="after")
    def _placeholders_declared(self) -> LiftedSkill:
        declared = {p.name for p in self.parameters}
        used = {name for step in self.steps for name in step.placeholders()}
        missing = sorted(used - declared)
        if missing:
            raise ValueError(
                "parameters: placeholders used but not declared: "
                + ", ".join(f"${m}" for m in missing)
                + " (declare each in 'parameters' with its quantity)"
            )
        names = [p.name for p in self.parameters]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise ValueError(f"parameters: declared twice: {', '.join(repeated)}")
        return self

    def placeholders(self) -> tuple[str, ...]:
        """Every placeholder used, unique, in order of appearance."""
        return tuple(dict.fromkeys(n for step in self.steps for n in step.placeholders()))

    def features(self) -> tuple[FeatureBase, ...]:
        """Every feature definition the skill reads, unique, in order of appearance."""
        return tuple(dict.fromkeys(f for step in self.steps for f in step.features()))

    def spec(self, name: str) -> ParameterSpec | None:
        """The declaration of placeholder ``name`` (without ``$``), if any."""
        return next((p for p in self.parameters if p.name == name), None)

    def summary(self, detail: bool = False) -> str:
        """Counts and placeholders; ``detail``: each step with its controllers by priority."""
        head = (
            f"{len(self.steps)} steps, {sum(len(s.controllers) for s in self.steps)} controllers, "
            f"placeholders: {', '.join('$' + p.name for p in self.parameters) or 'none'}"
        )
        if not detail:
            return head
        lines = [head]
        for i, step in enumerate(self.steps, 1):
            lines.append(f"{i}. {step.subtask}")
            lines.extend(f"   [{j}] {c.render()}" for j, c in enumerate(step.controllers, 1))
        return "\n".join(lines)


ParameterNumber = float | list[float] | list[list[float]] | str
"""A parameter value: a number, a 3-vector, a list of numbers or vectors, or a letter."""


class ParameterValue(Model):
    """A value with its unit, e.g. ``{value: 10, unit: "cm"}``.

    Units per quantity: :mod:`common.contracts.units`.
    """

    value: ParameterNumber
    unit: str = Field(description="m, cm, mm, N, rad, deg, s, m/s, cm/s, 1 (fraction/count)")
    rationale: str = ""


class ParameterAssignment(Model):
    """The Parameter Setter's output: a value for every placeholder of the lifted skill."""

    kind: Literal["parameters"] = "parameters"
    values: dict[str, ParameterValue]
    rationale: str = ""

    @field_validator("values")
    @classmethod
    def _strip_dollar(cls, values: dict[str, ParameterValue]) -> dict[str, ParameterValue]:
        return {name.lstrip("$"): value for name, value in values.items()}

    def summary(self, detail: bool = False) -> str:
        """``name=value unit`` for every placeholder, sorted."""
        del detail
        return ", ".join(f"{k}={v.value} {v.unit}" for k, v in sorted(self.values.items()))
