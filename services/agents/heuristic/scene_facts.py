"""What the Parameter Setter reads off the lifted skill and the view for one placeholder.

:class:`SceneFacts` answers, for a placeholder: which object its name ends with, which
controllers use it (and so which keypoints it is measured from), where a keypoint lies in
height — estimated from the object's point cloud the way the Vision Module will ground it
(``body``/``handle``/``front`` at mid height, ``top``/``rim``/``surface``/``end`` at the top,
``inside``/``lip``/``bottom`` on the support) — and what the held object is at that step.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from common.contracts.controllers import ControllerBase, GripperControl, is_placeholder
from common.contracts.errors import GroundingError
from common.contracts.features import ObjectKeypoint
from common.contracts.skill import LiftedSkill, LiftedStep
from services.agents.heuristic.language import slug
from services.agents.heuristic.measure import ObjectSize, SceneMeasure

Rule = tuple[object, str, str]
"""What a parameter rule returns: (SI value, unit, rationale)."""

TOP_PARTS = ("top", "rim", "surface", "end", "lid")
SUPPORT_PARTS = ("inside", "lip", "bottom", "floor", "base")


@dataclass(frozen=True)
class Usage:
    """One controller that reads a placeholder, in its step."""

    step_index: int
    step: LiftedStep
    controller: ControllerBase
    field: str


@dataclass
class SceneFacts:
    """Measurements and skill structure shared by every parameter rule."""

    measure: SceneMeasure
    skill: LiftedSkill
    family: str
    gentle: bool = False
    tool: str | None = None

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
        """Every controller (or step field) that reads ``$name``."""
        found = []
        for index, step in enumerate(self.skill.steps):
            for controller in step.controllers:
                for field_name in type(controller).model_fields:
                    value = getattr(controller, field_name)
                    if is_placeholder(value) and value[1:] == name:
                        found.append(Usage(index, step, controller, field_name))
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

    def size(self, label: str) -> ObjectSize | None:
        """The measured size of ``label``, or None if it is not visible enough."""
        try:
            return self.measure.size(label)
        except GroundingError:
            return None

    def keypoint_z(self, keypoint: str) -> float | None:
        """Estimated height (m) of ``keypoint`` from its object's cloud."""
        label = self.object_in(keypoint)
        size = self.size(label) if label else None
        if size is None:
            return None
        part = keypoint[len(slug(label)) + 1 :]
        if label == self.tool:
            return self.tool_face_z(label)
        if any(word in part for word in SUPPORT_PARTS):
            return size.bottom_z
        if any(word in part for word in TOP_PARTS):
            return size.top_z
        return size.mid_z

    def tool_face_z(self, label: str) -> float:
        """Height of the lowest part of a tool in hand (its working face), m."""
        points = self.measure.points(label).points
        return float(points[:, 2].min())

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
