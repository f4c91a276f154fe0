"""Build each role's CompletionRequest from its inputs and its prompt file.

A prompt file (``prompts/<role>.md``) has sections marked ``<!-- system -->``,
``<!-- user -->`` and ``<!-- refinement -->``; text above the first marker documents the file
and is not sent. Sections hold ``{{slot}}`` markers, filled here; ``{{image}}`` in the user
section is where the scene image goes. ``prompts/library.md`` supplies the shared
``{{controller_library}}`` (Table II) and ``{{feature_vocabulary}}`` (Table I); their tables
(``{{controller_table}}``, ``{{feature_table}}``) are built here from the rows each controller
and feature kind declares (:mod:`common.lib.control.controllers`,
:mod:`common.lib.control.features`), ``{{part_vocabulary}}`` from the Vision Module's
keypoint words (:mod:`common.lib.perception.keypoint_names`) and ``{{conventions}}`` from
:data:`CONVENTIONS`. The Skill Generator's and the Parameter Setter's ``{{scene_facts}}`` is
what depth measures of each object (the run's ``scene_facts`` artifact, :func:`scene_facts`);
the Skill Generator's ``{{what_to_write}}`` asks for every step or one subtask's
(:func:`what_to_write`).

On refinement (``previous`` and ``feedback`` given) the refinement section is appended to the
user message, carrying the role's previous output and the user's text feedback.

The request's ``context`` holds the same inputs as objects for the heuristic provider:
``instruction`` (str), ``observation`` (Observation), ``labels`` (sorted visible labels),
``decomposition``, ``lifted_skill``, ``previous`` (or None), ``feedback`` (str or None),
``scene`` (the SceneCloud, or None) and ``scene_facts`` (the MeasuredScene, or None).
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from common.contracts.base import Model
from common.contracts.errors import AgentError, ConfigError, did_you_mean
from common.contracts.messages import PromptImage, PromptReply
from common.contracts.observation import Observation
from common.contracts.robot import SafetyEnvelope
from common.contracts.scene import MeasuredScene
from common.contracts.skill import Decomposition, LiftedSkill
from common.contracts.stages import Stage
from common.contracts.units import UNIT_FACTORS
from common.lib.control.controllers.axis_align import SIGN_CONVENTION
from common.lib.control.controllers.registry import KINDS as CONTROLLER_KINDS
from common.lib.control.features.registry import KINDS as FEATURE_KINDS
from common.lib.control.features.state import HELD_CONVENTION, REFERENCE_CONVENTION
from common.lib.perception.keypoint_names import (
    CENTER_WORDS,
    FILLER_WORDS,
    PART_MEANINGS,
    PART_WORDS,
    SIDE_WORDS,
    TOOL_EXAMPLES,
    TOOL_WORDS,
)
from common.lib.perception.pointcloud import SceneCloud
from common.lib.providers.base import CompletionRequest, ImagePart, Message, Provider, TextPart
from common.lib.providers.images import image_payloads, png_size, redact_images, sha256_hex
from common.lib.providers.retry import ChatProvider
from services.agents.roles import LIBRARY_FILE, RoleSpec, role_spec

_MARKER = re.compile(r"^<!--\s*([a-z_]+)\s*-->\s*$", re.MULTILINE)
_SLOT = re.compile(r"\{\{\s*([a-z_]+)\s*\}\}")
_IMAGE_SLOT = "image"
_SECTIONS = ("system", "user", "refinement")


@dataclass(frozen=True)
class AgentInputs:
    """Everything a role may read to produce its output.

    ``previous`` is the role's earlier output and ``feedback`` the user's text about it
    (refinement: give both). The Skill Generator needs ``decomposition``, the Parameter
    Setter ``lifted_skill``; ``safety`` is the envelope the Parameter Setter must respect.
    ``subtask`` (0-based) asks the Skill Generator for that subtask's step only, ``written``
    being the steps already written for the earlier ones (``agents.skill_generator_requests
    = "per_subtask"``). ``naming`` is the rule the Parameter Setter's placeholder names must
    follow, when it has one (a rule-based setter beside a language-model Skill Generator).
    ``scene`` is the observation's back-projection when the caller keeps one (the heuristic
    roles measure from it); ``scene_facts`` the Vision Module's measurements of every visible
    object (the run's ``scene_facts`` artifact), shown to the Skill Generator and the
    Parameter Setter (``{{scene_facts}}``) and read by their rules alike.
    """

    instruction: str
    observation: Observation
    decomposition: Decomposition | None = None
    lifted_skill: LiftedSkill | None = None
    previous: Model | None = None
    feedback: str | None = None
    safety: SafetyEnvelope = field(default_factory=SafetyEnvelope)
    scene: SceneCloud | None = None
    subtask: int | None = None
    written: LiftedSkill | None = None
    naming: str = ""
    scene_facts: MeasuredScene | None = None


def read_sections(path: Path) -> dict[str, str]:
    """The marked sections of a prompt file (marker name → text, stripped)."""
    text = path.read_text(encoding="utf-8")
    pieces = _MARKER.split(text)
    # pieces = [preamble, name1, body1, name2, body2, ...]
    sections = {name: body.strip() for name, body in zip(pieces[1::2], pieces[2::2], strict=True)}
    if not sections:
        raise ConfigError(f"prompt file {path} has no <!-- section --> markers")
    return sections


def fill(text: str, slots: dict[str, str], *, where: str) -> str:
    """Replace every ``{{slot}}``; a slot with no value is a ConfigError naming it."""

    def value(match: re.Match[str]) -> str:
        name = match.group(1)
        if name not in slots:
            raise ConfigError(
                f"{where}: unknown prompt slot {{{{{name}}}}}" + did_you_mean(name, slots)
            )
        return slots[name]

    return _SLOT.sub(value, text)


def split_at_image(template: str, *, where: str) -> tuple[str, str]:
    """The user template's text before and after its one ``{{image}}`` slot."""
    pieces = re.split(r"\{\{\s*" + _IMAGE_SLOT + r"\s*\}\}", template)
    if len(pieces) != 2:
        raise ConfigError(f"{where}: the user section must hold {{{{image}}}} exactly once")
    return pieces[0].rstrip(), pieces[1].lstrip()


# --- the shared library tables ---------------------------------------------------------------


def feature_table() -> str:
    """Table I as a markdown table: one row per feature kind, in its order."""
    rows = [f"| {kind.prompt.text} | {kind.prompt.meaning} |" for kind in FEATURE_KINDS]
    return "\n".join(["| text | meaning |", "|---|---|", *rows])


def controller_table() -> str:
    """Table II as a markdown table: one row per controller kind, ``type(fields)`` first."""
    rows = [f"| `{kind.signature()}` | {kind.prompt} |" for kind in CONTROLLER_KINDS]
    return "\n".join(["| controller (fields) | objective |", "|---|---|", *rows])


def _words(words: list[str]) -> str:
    return ", ".join(f"`{w}`" for w in words)


def _also(side: str) -> str:
    synonyms = sorted(w for w, s in SIDE_WORDS.items() if s == side and w != side)
    return f" (also {_words(synonyms)})" if synonyms else ""


def part_vocabulary() -> str:
    """The words a keypoint may use after its object's label, from the Vision Module's
    vocabulary (:mod:`common.lib.perception.keypoint_names`), with what each names."""
    lines = [
        "Part and location words — the Vision Module's whole vocabulary: a keypoint whose words "
        "after the object's label are not listed here is rejected.",
        "",
    ]
    for part, meaning in PART_MEANINGS.items():
        synonyms = sorted(w for w, p in PART_WORDS.items() if p == part and w != part)
        also = f" (also {_words(synonyms)})" if synonyms else ""
        lines.append(f"- `{part}`{also}: {meaning}")
    lines += [
        f"- the working end of a tool held in the gripper: any of {_words(sorted(TOOL_WORDS))},"
        f" or `face` alone, e.g. {_words(list(TOOL_EXAMPLES))}",
        f"- sides: `left` and `right` are the robot's (world +y and −y); `front`{_also('front')}"
        f" is the side facing the camera, `back`{_also('back')} the side away from it. With a "
        "part, a side moves the point to that side of the part (`white_bowl_rim_front`); alone, "
        "it names that side's face of the object (`drawer_front_center`); two sides join with "
        "`-` (`front-left`)",
        f"- {_words(sorted(CENTER_WORDS))} add nothing, and {_words(sorted(FILLER_WORDS))} are "
        "ignored: with no part word a keypoint names the object's body (`ball_center`)",
    ]
    return "\n".join(lines)


CONVENTIONS = (HELD_CONVENTION, REFERENCE_CONVENTION, SIGN_CONVENTION)
"""How a skill is executed, as every prompt states it (each text lives beside its code)."""


def conventions() -> str:
    """The execution conventions as a bullet list."""
    return "\n".join(f"- {text}" for text in CONVENTIONS)


def library_sections() -> dict[str, str]:
    """The shared sections of ``prompts/library.md`` with their tables filled in."""
    tables = {
        "feature_table": feature_table(),
        "controller_table": controller_table(),
        "part_vocabulary": part_vocabulary(),
        "conventions": conventions(),
    }
    return {
        name: fill(text, tables, where=str(LIBRARY_FILE))
        for name, text in read_sections(LIBRARY_FILE).items()
    }


# --- renderings of the inputs -----------------------------------------------------------------


def scene_labels(observation: Observation) -> list[str]:
    """The distinct segment labels the camera reports, sorted."""
    return sorted(set(observation.labels.values()))


def robot_summary(observation: Observation) -> str:
    """The robot state at capture, in one line (base frame)."""
    state = observation.robot_state
    x, y, z = state.tcp_pose.position
    width = state.gripper_width_m * 100
    return f"gripper (TCP) at x={x:.3f} m, y={y:.3f} m, z={z:.3f} m, finger opening {width:.1f} cm"


def scene_facts(facts: MeasuredScene | None) -> str:
    """What depth says of each visible object, one line each (base frame): the run's
    ``scene_facts`` artifact, the measurements the rule-based agents work from too."""
    if facts is None:
        return "(no depth measurements with this request)"
    return facts.lines()


def render_decomposition(decomposition: Decomposition) -> str:
    """Numbered subtasks: ``1. approach_ball: Move above the ball.``."""
    return "\n".join(
        f"{i}. {s.name}: {s.description}" for i, s in enumerate(decomposition.subtasks, 1)
    )


def render_lifted_skill(skill: LiftedSkill) -> str:
    """Each step with its controllers in the paper's notation, highest priority first."""
    lines = []
    for i, step in enumerate(skill.steps, 1):
        timing = [
            f"{name}={value}"
            for name in ("duration", "speed")
            if (value := getattr(step, name)) is not None
        ]
        lines.append(f"{i}. {step.subtask}" + (f" ({', '.join(timing)})" if timing else ""))
        lines.extend(f"   [{j}] {c.render()}" for j, c in enumerate(step.controllers, 1))
    return "\n".join(lines)


def render_parameters(skill: LiftedSkill) -> str:
    """One line per placeholder: quantity, shape, accepted units, description."""
    lines = []
    for spec in skill.parameters:
        units = ", ".join(u for u in UNIT_FACTORS[spec.quantity] if u != "n")
        if spec.shape == "letter":
            units = '"letter"'
        text = f"- ${spec.name}: {spec.quantity}, {spec.shape}; units: {units}"
        lines.append(text + (f" — {spec.description}" if spec.description else ""))
    return "\n".join(lines) if lines else "(none)"


def render_limits(safety: SafetyEnvelope) -> str:
    """The safety envelope in words."""
    lo, hi = safety.workspace_min_m, safety.workspace_max_m
    box = ", ".join(
        f"{a} in [{low:g}, {high:g}] m" for a, low, high in zip("xyz", lo, hi, strict=True)
    )
    return (
        f"- the gripper stays inside the workspace box {box}\n"
        f"- contact force at most {safety.max_force_n:g} N, grip force at most "
        f"{safety.max_grip_force_n:g} N\n"
        f"- speed at most {safety.max_speed_mps:g} m/s, turning at most "
        f"{safety.max_angular_speed_radps:g} rad/s\n"
        f"- one step turns the gripper through at most {safety.max_step_turn_rad:g} rad "
        "(AxisWaypoint angles): turn further in strokes, opening the gripper and turning back "
        "between them"
    )


# --- the request ------------------------------------------------------------------------------

ANSWER_TOKENS = {"skill_generator": (500, 400), "parameter_setter": (300, 80)}
"""Role → (base, per item) output tokens an answer needs, items being the subtasks (Skill
Generator) or the placeholders (Parameter Setter): twice the largest per step (≈ 190) and
per value (≈ 30) of the conformance skills' compact JSON, for indentation and wording."""


def answer_tokens(role: str, inputs: AgentInputs) -> int:
    """The output tokens ``role``'s answer needs for ``inputs`` (0: the setting decides)."""
    if role not in ANSWER_TOKENS:
        return 0
    base, per_item = ANSWER_TOKENS[role]
    if role == "skill_generator" and inputs.decomposition is not None:
        steps = 1 if inputs.subtask is not None else len(inputs.decomposition.subtasks)
        return base + per_item * steps
    if role == "parameter_setter" and inputs.lifted_skill is not None:
        return base + per_item * len(inputs.lifted_skill.parameters)
    return 0


def conflicts(written: LiftedSkill, step: LiftedSkill) -> str | None:
    """A placeholder ``step`` declares otherwise than the steps already ``written`` do."""
    before = {p.name: p for p in written.parameters}
    clashes = [
        f"${p.name} is declared as {p.quantity} ({p.shape}) here but as "
        f"{before[p.name].quantity} ({before[p.name].shape}) in an earlier step"
        for p in step.parameters
        if p.name in before
        and (p.quantity, p.shape) != (before[p.name].quantity, before[p.name].shape)
    ]
    if not clashes:
        return None
    return "; ".join(clashes) + ": reuse a name only for the same quantity, or choose another"


def append_steps(written: LiftedSkill | None, step: LiftedSkill) -> LiftedSkill:
    """The steps ``written`` so far followed by ``step``'s, each placeholder declared once."""
    if written is None:
        return step
    declared = {p.name for p in written.parameters}
    return LiftedSkill(
        steps=[*written.steps, *step.steps],
        parameters=[*written.parameters, *(p for p in step.parameters if p.name not in declared)],
    )


def steps_against_subtasks(
    decomposition: Decomposition, subtask: int | None = None, earlier: LiftedSkill | None = None
) -> Callable[[LiftedSkill], str | None]:
    """The check of a Skill Generator answer: one step per subtask asked for (all, or the
    one ``subtask``), same names, same order, and no placeholder declared otherwise than in
    the ``earlier`` steps (the problem in words, or None)."""
    wanted = [s.name for s in decomposition.subtasks]
    if subtask is not None:
        wanted = wanted[subtask : subtask + 1]

    def check(skill: LiftedSkill) -> str | None:
        written = [step.subtask for step in skill.steps]
        if written == wanted:
            return conflicts(earlier, skill) if earlier is not None else None
        unknown = [name for name in written if name not in wanted]
        missing = [name for name in wanted if name not in written]
        details = []
        if unknown:
            details.append("steps that match no subtask: " + ", ".join(unknown))
        if missing:
            details.append("subtasks with no step: " + ", ".join(missing))
        if not details:
            details.append("the steps are out of order: " + ", ".join(written))
        return (
            "the steps must be the subtasks, one step each, in order ("
            + ", ".join(wanted)
            + "); "
            + "; ".join(details)
        )

    return check


def what_to_write(inputs: AgentInputs) -> str:
    """The Skill Generator's task: every step, or one subtask's step after those written."""
    naming = f"\n\n{inputs.naming}" if inputs.naming else ""
    if inputs.subtask is None:
        return "Write the lifted skill: one step per subtask, with the same names." + naming
    assert inputs.decomposition is not None
    name = inputs.decomposition.subtasks[inputs.subtask].name
    text = (
        f"Write only the step of subtask {inputs.subtask + 1}, {name}: a lifted skill with that "
        "one step and the placeholders it uses."
    )
    if inputs.written is not None and inputs.written.steps:
        declared = ", ".join(f"${p.name} ({p.quantity})" for p in inputs.written.parameters)
        text += (
            " The steps of the earlier subtasks, already written:\n"
            + render_lifted_skill(inputs.written)
            + f"\nTheir placeholders: {declared or 'none'}. Reuse a placeholder's name where "
            "your step means the same quantity, and declare it again as it is declared there."
        )
    return text + naming


def _role_slots(spec: RoleSpec, inputs: AgentInputs) -> dict[str, str]:
    if spec.name == "skill_generator":
        if inputs.decomposition is None:
            raise AgentError("the Skill Generator needs the decomposition; none was given")
        return {
            "decomposition": render_decomposition(inputs.decomposition),
            "what_to_write": what_to_write(inputs),
        }
    if spec.name == "parameter_setter":
        if inputs.lifted_skill is None:
            raise AgentError("the Parameter Setter needs the lifted skill; none was given")
        return {
            "lifted_skill": render_lifted_skill(inputs.lifted_skill),
            "parameters": render_parameters(inputs.lifted_skill),
            "limits": render_limits(inputs.safety),
        }
    return {}


def _refinement_slots(spec: RoleSpec, inputs: AgentInputs) -> dict[str, str] | None:
    if inputs.previous is None and not inputs.feedback:
        return None
    if inputs.previous is None or not inputs.feedback:
        raise AgentError(
            f"refining the {spec.title} needs both its previous output and the feedback text"
        )
    if not isinstance(inputs.previous, spec.schema):
        raise AgentError(
            f"the {spec.title}'s previous output must be a {spec.schema.__name__}, "
            f"got {type(inputs.previous).__name__}"
        )
    previous = json.dumps(inputs.previous.model_dump(mode="json"), indent=1)
    return {"previous_output": previous, "feedback": inputs.feedback.strip()}


def build_request(role: str, inputs: AgentInputs) -> CompletionRequest[Any]:
    """The CompletionRequest of ``role`` for ``inputs`` (see the module docstring)."""
    spec = role_spec(role)
    sections = read_sections(spec.prompt_file)
    library = library_sections()
    missing = [name for name in _SECTIONS if name not in sections]
    if missing:
        raise ConfigError(f"prompt file {spec.prompt_file} lacks section(s) {', '.join(missing)}")
    width, height = inputs.observation.rgb.shape[1], inputs.observation.rgb.shape[0]
    labels = scene_labels(inputs.observation)
    slots = {
        "controller_library": library["controller_library"],
        "feature_vocabulary": library["feature_vocabulary"],
        "instruction": inputs.instruction.strip(),
        "scene_labels": ", ".join(labels) or "(none)",
        "robot_state": robot_summary(inputs.observation),
        "scene_facts": scene_facts(inputs.scene_facts),
        "image_size": f"{width}×{height}",
        **_role_slots(spec, inputs),
    }
    where = str(spec.prompt_file)
    system = fill(sections["system"], slots, where=where)
    before, after = (
        fill(t, slots, where=where) for t in split_at_image(sections["user"], where=where)
    )
    refinement = _refinement_slots(spec, inputs)
    if refinement is not None:
        after += "\n\n" + fill(sections["refinement"], {**slots, **refinement}, where=where)
    context = {
        "instruction": inputs.instruction,
        "observation": inputs.observation,
        "labels": labels,
        "decomposition": inputs.decomposition,
        "lifted_skill": inputs.lifted_skill,
        "previous": inputs.previous,
        "feedback": inputs.feedback,
        "scene": inputs.scene,
        "scene_facts": inputs.scene_facts,
    }
    check = None
    if spec.name == "skill_generator" and inputs.decomposition is not None:
        check = steps_against_subtasks(inputs.decomposition, inputs.subtask, inputs.written)
    return CompletionRequest(
        role=spec.name,
        system=system,
        messages=(
            Message("user", (TextPart(before), ImagePart(inputs.observation.rgb), TextPart(after))),
        ),
        schema=spec.schema,
        context=context,
        check=check,
        output_tokens=answer_tokens(spec.name, inputs),
    )


def render_prompt(
    request: CompletionRequest[Any], provider: Provider, inputs: Mapping[Stage, int]
) -> PromptReply:
    """``request`` as ``provider`` would send it, images by reference (``gta2 prompt``)."""
    images = [
        PromptImage(sha256=sha256_hex(png), width=w, height=h, png_bytes=len(png))
        for png in (image.png for image in request.images())
        for w, h in [png_size(png)]
    ]
    messages = []
    for message in request.messages:
        parts = [
            f"[image sha256:{sha256_hex(part.png)}]" if isinstance(part, ImagePart) else part.text
            for part in message.parts
        ]
        messages.append((message.role, parts))
    body = None
    if isinstance(provider, ChatProvider):
        payloads = image_payloads(image.png for image in request.images())
        body = redact_images(provider.request_body(provider.start(request)), payloads)
    info = provider.info()
    return PromptReply(
        role=request.role,
        provider=info.provider,
        model=info.model,
        inputs=dict(inputs),
        system=request.system,
        messages=messages,
        images=images,
        schema_name=request.schema_name,
        json_schema=request.json_schema(),
        body=body,
    )
