"""What the Parameter Setter reads off the lifted skill and the view for one placeholder.

:class:`SceneFacts` answers, for a placeholder: which object its name ends with, which
controllers use it (and so which keypoints it is measured from), where a keypoint lies in
height — estimated from the object's extents the way the Vision Module will ground it (the
keypoint name read by :mod:`common.lib.perception.keypoint_names`: ``top``/``rim``/
``surface`` at the top, ``inside``/``lip``/``bottom`` at the underside, faces and ends at
the middle of what is seen of them, a tool's working end where
:func:`common.lib.perception.held.working_end` puts it, a body or a handle at mid height) —
and what the held object is at that step.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from functools import cached_property
from typing import TypeVar

from common.contracts.controllers import ControllerBase, GripperControl, is_placeholder
from common.contracts.errors import GroundingError
from common.contracts.features import ObjectKeypoint
from common.contracts.skill import LiftedSkill, LiftedStep
from common.lib.perception.bulk import fitted_bulk
from common.lib.perception.extents import ObjectExtents
from common.lib.perception.held import tool_frame, working_end
from common.lib.perception.keypoint_names import all_words, parse_part, split_keypoint
from common.lib.perception.words import slug
from services.agents.heuristic.measure import SceneMeasure

Rule = tuple[object, str, str]
"""What a parameter rule returns: (SI value, unit, rationale)."""
RuleFn = Callable[["SceneFacts", str], Rule]
"""A parameter rule: the facts and the placeholder's name → its value."""


def fixed(value: object, unit: str, why: str) -> RuleFn:
    """A rule whose value does not depend on the scene (lists are copied for each use)."""

    def rule(facts: SceneFacts, name: str) -> Rule:
        del facts, name
        return (list(value) if isinstance(value, list) else value), unit, why

    return rule


def gentle(value: float, gentle_value: float, unit: str, why: str) -> RuleFn:
    """``value``, or ``gentle_value`` when the instruction asks to be gentle."""

    def rule(facts: SceneFacts, name: str) -> Rule:
        del name
        if facts.gentle:
            return gentle_value, unit, f"{why} (gently)"
        return value, unit, why

    return rule


PART_HEIGHTS = {
    "top": "top_z",
    "rim": "top_z",
    "surface": "top_z",
    "inside": "underside_z",
    "lip": "underside_z",
    "bottom": "underside_z",
    "face": "visible_mid_z",
    "end": "visible_mid_z",
}
"""Part → the height of the extents it lies at (anything else, a body or a handle: mid_z)."""


@dataclass(frozen=True)
class Usage:
    """One controller that reads a placeholder, in its step."""

    step_index: int
    step: LiftedStep
    controller: ControllerBase
    field: str


_T = TypeVar("_T")


@dataclass
class SceneFacts:
    """Measurements and skill structure shared by every parameter rule."""

    measure: SceneMeasure
    skill: LiftedSkill
    family: str
    gentle: bool = False
    tool: str | None = None
    _memo: dict[Hashable, object] = field(default_factory=dict, repr=False)

    def remembered(self, key: Hashable, compute: Callable[[], _T]) -> _T:
        """``compute()``, once per key for these facts (several placeholders' rules ask for
        one result: a stroke's spot gives its distance, its offset and its turn)."""
        if key not in self._memo:
            self._memo[key] = compute()
        return self._memo[key]  # type: ignore[return-value]

    @cached_property
    def slugs(self) -> dict[str, str]:
        """Label slug → label, longest first."""
        pairs = {slug(label): label for label in self.measure.labels}
        return dict(sorted(pairs.items(), key=lambda kv: -len(kv[0])))

    def object_in(self, text: str) -> str | None:
        """The label whose slug ends ``text`` (a placeholder) or starts it (a keypoint)."""
        for s, label in self.slugs.items():
            if text == s or text.endswith("_" + s) or text.startswith(s + "_"):
                return label
        return None

    def usages(self, name: str) -> list[Usage]:
        """Every controller (or step field) that reads ``$name``, in skill order."""
        return list(self._usages.get(name, ()))

    @cached_property
    def _usages(self) -> dict[str, list[Usage]]:
        """Placeholder name → its usages (the rules ask for one placeholder many times)."""
        found: dict[str, list[Usage]] = {}
        for index, step in enumerate(self.skill.steps):
            for controller in step.controllers:
                for field_name in type(controller).model_fields:
                    value = getattr(controller, field_name)
                    if is_placeholder(value):
                        usage = Usage(index, step, controller, field_name)
                        found.setdefault(value[1:], []).append(usage)
        return found

    def reference_of(self, name: str) -> str | None:
        """The object keypoint a placeholder's first controller measures from."""
        for usage in self.usages(name):
            reference = getattr(usage.controller, "reference", None) or getattr(
                usage.controller, "center", None
            )
            if isinstance(reference, ObjectKeypoint):
                return reference.name
        return None

    def control_of(self, name: str) -> str | None:
        """The keypoint a placeholder's first controller moves (``eef_tcp`` or an object's)."""
        for usage in self.usages(name):
            control = getattr(usage.controller, "control", None)
            if control is not None:
                return str(control)
        return None

    def size(self, label: str) -> ObjectExtents | None:
        """The measured size of ``label``, or None if it is not visible enough."""
        return self.measure.size_if_seen(label)

    def keypoint_z(self, keypoint: str) -> float | None:
        """Estimated height (m) of ``keypoint`` from its object's extents; None when the name
        or the object cannot be read."""
        try:
            name = split_keypoint(keypoint, self.measure.labels, all_words())
            part = parse_part(name.part_words, keypoint=keypoint).part
        except GroundingError:
            return None
        size = self.size(name.label)
        if size is None:
            return None
        if name.label == self.tool or part == "tool":
            return self.tool_face_z(name.label)
        if part == "body":  # where the Vision Module will put it: a fitted bulk's centre
            bulk = fitted_bulk(self.measure.cloud, name.label)
            if bulk is not None:
                return float(bulk.center[2])
        return float(getattr(size, PART_HEIGHTS.get(part, "mid_z")))

    def tool_face_z(self, label: str) -> float:
        """Height of the working face of the tool in hand (m)."""
        observation = self.measure.observation
        end = working_end(
            self.measure.points(label), tool_frame(observation), observation=observation
        )
        return float(end.center[2])

    def held_at(self, step_index: int) -> str | None:
        """The object held during step ``step_index`` (grasped earlier, not released)."""
        held = None
        for step in self.skill.steps[:step_index]:
            for controller in step.controllers:
                if isinstance(controller, GripperControl):
                    held = self._grasped(step) if controller.state == "close" else None
        return held

    def _grasped(self, step: LiftedStep) -> str | None:
        index = self.skill.steps.index(step)
        for earlier in reversed(self.skill.steps[: index + 1]):
            for controller in earlier.controllers:
                reference = getattr(controller, "reference", None)
                if isinstance(reference, ObjectKeypoint) and str(controller.control) == "eef_tcp":
                    return self.object_in(reference.name)
        return None

    def targets_of(self, stem: str) -> dict[str, list[str]]:
        """For placeholders ``<stem>_*``: target object → placeholder names, in skill order."""
        groups: dict[str, list[str]] = {}
        for spec in self.skill.parameters:
            if not spec.name.startswith(stem + "_"):
                continue
            reference = self.reference_of(spec.name)
            target = self.object_in(reference) if reference else None
            groups.setdefault(target or "", []).append(spec.name)
        return groups
