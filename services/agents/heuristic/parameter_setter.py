"""The heuristic Parameter Setter: a value with its unit for every placeholder.

A placeholder is named ``<stem>`` or ``<stem>_<object>``; the stem selects a rule
(:mod:`.rules_pick`, :mod:`.rules_contact`), the object (label words joined by ``_``) and the
controllers that use the placeholder tell the rule what to measure in the observation. A
placeholder with an unknown stem gets a cautious default for its quantity when its name says
what it is (``…height``, ``…force``, ``…speed``…), else an AgentError naming it and listing
the stems understood. "gently", "carefully" or "slowly" in the instruction lower forces and
speeds.
"""

from __future__ import annotations

from typing import Any

from common.contracts.errors import AgentError
from common.contracts.features import ObjectKeypoint
from common.contracts.observation import Observation
from common.contracts.scene import MeasuredScene
from common.contracts.skill import LiftedSkill, ParameterAssignment, ParameterSpec, ParameterValue
from common.lib.perception.pointcloud import SceneCloud
from common.lib.providers.base import CompletionRequest
from services.agents.heuristic.families import LLM_HINT, recognise
from services.agents.heuristic.feedback import refine_parameters
from services.agents.heuristic.measure import SceneMeasure
from services.agents.heuristic.rules_contact import CONTACT_RULES
from services.agents.heuristic.rules_pick import PICK_RULES
from services.agents.heuristic.rules_pour import POUR_RULES
from services.agents.heuristic.scene_facts import Rule, SceneFacts

RULES = {**PICK_RULES, **CONTACT_RULES, **POUR_RULES}
"""Every placeholder stem the setter knows → its rule."""

GENTLE_WORDS = frozenset({"gently", "gentle", "carefully", "careful", "slowly", "slow", "softly"})

FALLBACKS: tuple[tuple[str, str, Any, str], ...] = (
    ("force", "force", 5.0, "N"),
    ("speed", "speed", 0.08, "m/s"),
    ("duration", "time", 3.0, "s"),
    ("time", "time", 3.0, "s"),
    ("height", "length", 0.1, "m"),
    ("clearance", "length", 0.05, "m"),
    ("radius", "length", 0.04, "m"),
    ("angle", "angle", 0.0, "rad"),
)
"""(word in the name, quantity, default, unit) for placeholders no rule knows."""


def naming_rule() -> str:
    """The placeholder names this setter has values for, in words (for a Skill Generator
    that is not rule-based writing for it)."""
    defaults = ", ".join(f"`{word}` ({quantity})" for word, quantity, _v, _u in FALLBACKS)
    return (
        "The Parameter Setter sets values by the placeholder's name: use one of these stems, "
        "or a stem followed by _<object> (`approach_offset_ball`): "
        + ", ".join(f"`{stem}`" for stem in sorted(RULES))
        + f". Another name gets a default only if it contains {defaults}."
    )


def stem_of(name: str) -> str | None:
    """The longest known stem that ``name`` is or starts with (``stem_…``)."""
    for stem in sorted(RULES, key=len, reverse=True):
        if name == stem or name.startswith(stem + "_"):
            return stem
    return None


def _fallback(spec: ParameterSpec) -> Rule | None:
    for word, quantity, value, unit in FALLBACKS:
        if word in spec.name and spec.quantity == quantity:
            if spec.shape == "vector3":
                return [0.0, 0.0, value], unit, f"default for a {quantity} (no rule for it)"
            if spec.shape == "scalar_list":
                return [value], unit, f"default for a {quantity} (no rule for it)"
            return value, unit, f"default for a {quantity} (no rule for it)"
    return None


def _require_visible_objects(facts: SceneFacts) -> None:
    """Every object keypoint of the skill names a visible object (a reused skill may not)."""
    names = {
        keypoint.name
        for step in facts.skill.steps
        for feature in step.features()
        for keypoint in feature.keypoints()
        if isinstance(keypoint, ObjectKeypoint)
    }
    missing = sorted(name for name in names if facts.object_in(name) is None)
    if missing:
        raise AgentError(
            f"the skill uses keypoints of objects not in this view: {', '.join(missing)}; "
            f"visible: {', '.join(sorted(facts.measure.labels))}",
            hint="the skill was written for other objects: submit the instruction for this "
            "scene instead of reusing the skill, or give the Skill Generator feedback "
            "('use the <label> instead')",
        )


def assign(
    instruction: str,
    observation: Observation,
    skill: LiftedSkill,
    cloud: SceneCloud | None = None,
    facts: MeasuredScene | None = None,
) -> ParameterAssignment:
    """Values for every placeholder of ``skill`` in the scene of ``observation`` (``cloud``:
    its back-projection, when the caller has it; ``facts``: the run's scene facts)."""
    measure = SceneMeasure(observation, cloud, facts)
    recognised = recognise(instruction, measure.labels, role="parameter_setter")
    facts = SceneFacts(
        measure=measure,
        skill=skill,
        family=recognised.family.name,
        gentle=bool(GENTLE_WORDS & set(recognised.tokens)),
        tool=measure.in_hand(),
    )
    _require_visible_objects(facts)
    values: dict[str, ParameterValue] = {}
    unknown = []
    for spec in skill.parameters:
        stem = stem_of(spec.name)
        result = RULES[stem](facts, spec.name) if stem else _fallback(spec)
        if result is None:
            unknown.append(spec.name)
            continue
        value, unit, rationale = result
        values[spec.name] = ParameterValue(value=value, unit=unit, rationale=rationale)
    if unknown:
        raise AgentError(
            "the heuristic parameter setter has no rule for placeholder(s) "
            + ", ".join(f"${n}" for n in unknown)
            + f"; it knows the stems {', '.join(sorted(RULES))} (a name may add _<object>) "
            "and defaults names containing " + ", ".join(sorted({f[0] for f in FALLBACKS})),
            hint=LLM_HINT.replace("{ROLE}", "PARAMETER_SETTER"),
            cause="lifted_skill",  # the names are the Skill Generator's to change
        )
    return ParameterAssignment(
        values=values,
        rationale=f"{recognised.family.name} task: values measured from the view "
        f"({len(values)} placeholders)",
    )


def parameter_setter(request: CompletionRequest[Any]) -> ParameterAssignment:
    """The heuristic provider callable of the ``parameter_setter`` role."""
    context = request.context
    skill = context.get("lifted_skill")
    if skill is None:
        raise AgentError("the Parameter Setter needs the lifted skill; none was given")
    previous, feedback = context.get("previous"), context.get("feedback")
    if previous is not None and feedback:
        labels = sorted(set(context["observation"].labels.values()))
        return refine_parameters(previous, feedback, skill, labels)
    return assign(
        context["instruction"],
        context["observation"],
        skill,
        context.get("scene"),
        context.get("scene_facts"),
    )
