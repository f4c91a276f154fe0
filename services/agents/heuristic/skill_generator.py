"""The heuristic Skill Generator: one lifted step per subtask, from step templates.

It recognises the task family in the instruction, sees which tool (if any) is in the gripper,
then reads each subtask of the decomposition it is given — its action and the objects it
names (:mod:`.subtasks`) — and writes the step the family's template for that action makes
(:mod:`.steps_pick`, :mod:`.steps_contact`, :mod:`.steps_turn`). A decomposition written by
someone else (an LLM, a person) works as long as its subtasks use the actions and object
labels documented in the README. A subtask it cannot read is an AgentError naming it and
listing the actions the family understands.
"""

from __future__ import annotations

from collections.abc import Callable
from types import MappingProxyType
from typing import Any

from common.contracts.errors import AgentError
from common.contracts.observation import Observation
from common.contracts.scene import MeasuredScene
from common.contracts.skill import Decomposition, LiftedSkill
from common.lib.perception.pointcloud import SceneCloud
from common.lib.providers.base import CompletionRequest
from services.agents.heuristic import steps_contact as contact
from services.agents.heuristic import steps_tools as tools
from services.agents.heuristic import steps_turn as turning
from services.agents.heuristic.context import SkillContext
from services.agents.heuristic.families import LLM_HINT, recognise
from services.agents.heuristic.feedback import refine_skill
from services.agents.heuristic.measure import SceneMeasure
from services.agents.heuristic.steps_pick import PICK_STEPS
from services.agents.heuristic.subtasks import ReadSubtask, read_subtask

StepTemplate = Callable[[SkillContext, ReadSubtask], None]

_TOOL_LIFT = {"retreat": tools.tool_lift, "lift": tools.tool_lift}


def _button_or_pick(at_button: StepTemplate, action: str) -> StepTemplate:
    """The button template for a subtask about a button; for one about anything else (an
    object moved out of the way in front of it first) the picking template of ``action``."""

    def template(ctx: SkillContext, sub: ReadSubtask) -> None:
        about_button = any(contact.is_button(o) for o in sub.objects)
        (at_button if about_button else PICK_STEPS[action])(ctx, sub)

    template.__doc__ = at_button.__doc__
    return template


FAMILY_STEPS: MappingProxyType[str, dict[str, StepTemplate]] = MappingProxyType(
    {
        "place": dict(PICK_STEPS),
        "pick_up": dict(PICK_STEPS),
        "sort": dict(PICK_STEPS),
        "fix_typo": dict(PICK_STEPS),
        "pour": {
            **PICK_STEPS,
            "approach": turning.pour_approach,
            "descend": turning.pour_descend,
            "carry": turning.pour_carry,
            "pour": turning.pour_tilt,
            "upright": turning.pour_upright,
        },
        "unscrew": {**PICK_STEPS, "turn": turning.unscrew_turn, "regrip": turning.unscrew_regrip},
        "close_drawer": {
            "approach": contact.drawer_approach,
            "lower": contact.drawer_lower,
            "descend": contact.drawer_lower,
            "push": contact.drawer_push,
            "retreat": contact.drawer_back_off,
        },
        "press_button": {
            **PICK_STEPS,
            "approach": _button_or_pick(contact.button_approach, "approach"),
            "press": contact.button_press,
            "push": contact.button_press,
            "retreat": _button_or_pick(contact.button_back_off, "retreat"),
        },
        "erase": {
            "approach": contact.erase_approach,
            "contact": contact.erase_contact,
            "lower": contact.erase_contact,
            "descend": contact.erase_contact,
            "wipe": contact.erase_wipe,
            **_TOOL_LIFT,
        },
        "iron": {
            "approach": tools.iron_approach,
            "contact": tools.iron_contact,
            "lower": tools.iron_contact,
            "descend": tools.iron_contact,
            "iron": tools.iron_stroke,
            "carry": tools.iron_stroke,
            **_TOOL_LIFT,
        },
        "cut": {
            "approach": tools.cut_approach,
            "cut": tools.cut_through,
            "lower": tools.cut_through,
            "descend": tools.cut_through,
            "push": tools.cut_through,
            "press": tools.cut_through,
            **_TOOL_LIFT,
        },
        "sweep": {
            "approach": tools.sweep_approach,
            "lower": tools.sweep_lower,
            "contact": tools.sweep_lower,
            "descend": tools.sweep_lower,
            "sweep": tools.sweep_stroke,
            "gather": tools.sweep_gather,
            "push": tools.sweep_push_in,
            **_TOOL_LIFT,
        },
    }
)
"""Task family → action → step template."""


def generate(
    instruction: str,
    observation: Observation,
    decomposition: Decomposition,
    cloud: SceneCloud | None = None,
    facts: MeasuredScene | None = None,
) -> LiftedSkill:
    """The lifted skill for ``decomposition`` (see the module docstring; ``cloud``: the
    observation's back-projection, when the caller has it; ``facts``: the run's scene
    facts)."""
    labels = tuple(sorted(set(observation.labels.values())))
    recognised = recognise(instruction, labels, role="skill_generator")
    family = recognised.family.name
    ctx = SkillContext(
        family=family,
        labels=labels,
        instruction=recognised.tokens,
        tool=SceneMeasure(observation, cloud, facts).in_hand(),
        handle_grasp=family == "pour" or "handle" in recognised.tokens,
    )
    templates = FAMILY_STEPS[family]
    for subtask in decomposition.subtasks:
        read = read_subtask(subtask, labels)
        template = templates.get(read.action or "")
        if template is None:
            raise AgentError(
                f"subtask {subtask.name!r} ({subtask.description!r}): the heuristic skill "
                f"generator cannot realise action {read.action or '(none found)'!r} in a "
                f"{family} task; it understands: {', '.join(sorted(templates))}",
                hint="rename the subtask with one of these actions, or "
                + LLM_HINT.replace("{ROLE}", "SKILL_GENERATOR"),
            )
        template(ctx, read)
    return ctx.draft.skill()


def skill_generator(request: CompletionRequest[Any]) -> LiftedSkill:
    """The heuristic provider callable of the ``skill_generator`` role."""
    context = request.context
    previous, feedback = context.get("previous"), context.get("feedback")
    if previous is not None and feedback:
        return refine_skill(previous, feedback, context["observation"])
    decomposition = context.get("decomposition")
    if decomposition is None:
        raise AgentError("the Skill Generator needs the decomposition; none was given")
    return generate(
        context["instruction"],
        context["observation"],
        decomposition,
        context.get("scene"),
        context.get("scene_facts"),
    )
