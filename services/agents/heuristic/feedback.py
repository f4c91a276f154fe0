"""Text feedback the heuristic agents understand, and exactly what each phrase changes.

Parameter Setter (the previous assignment is revised, nothing else):

===========================================  ================================================
phrase                                        change
===========================================  ================================================
"higher" / "raise …" / "more clearance"       heights +3 cm: ``lift_height``, ``pickup_height``,
                                              ``wall_clearance``, ``hover_height`` and the z of
                                              ``place_offset`` / ``pour_offset``
"lower" (the word alone)                      the same heights −3 cm (never below 0)
"more force" / "harder" / "firmer"            every force ×1.5
"less force" / "softer" / "gentler"           every force ÷1.5
"slower" / "more slowly"                      every speed ÷1.5, every duration ×1.5
"faster" / "quicker"                          every speed ×1.5, every duration ÷1.5
"further left|right|forward|back"             placement offsets (``place_offset``,
  ("… toward the robot", "… away")            ``slot_offset``, ``aside_offset``,
                                              ``pour_offset``) 2 cm along ±world y / ±world x
===========================================  ================================================

Directions are the robot's: left = +y, right = −y, forward / away = +x, back / toward the
robot = −x; "too far left", "too high", "too low" ask for the other way. "by 5 cm", "2 mm",
"3 N" set the amount (the words and units of :mod:`common.lib.perception.phrases`). Words
naming a placeholder, a step or an object ("lift", "release", "the ball") narrow the change
to the placeholders whose names or descriptions contain them: "lift the ball higher before
moving" changes only ``lift_height``.

Skill Generator and Task Decomposer: "use the other <object>" (or "use the <label>
instead") swaps the object everywhere for the other visible object of that kind (the
black nut for the silver nut); the decomposer also takes "skip <word>" (drops the subtasks
whose names contain the word). Anything else is an AgentError listing these phrases.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from common.contracts.errors import AgentError, GroundingError
from common.contracts.observation import Observation
from common.contracts.skill import (
    Decomposition,
    LiftedSkill,
    ParameterAssignment,
    ParameterSpec,
    ParameterValue,
    Subtask,
)
from common.contracts.units import SI_UNITS, to_si
from common.lib.perception.labels import find_mentions, other_label
from common.lib.perception.phrases import (
    find_adjustment,
    find_amount,
    find_direction,
    phrase_words,
)
from common.lib.perception.words import slug, words_of
from services.agents.heuristic.language import normalise

HEIGHT_STEP_M, SHIFT_STEP_M, FORCE_FACTOR, SPEED_FACTOR = 0.03, 0.02, 1.5, 1.5
HEIGHT_STEMS = ("lift_height", "pickup_height", "wall_clearance", "hover_height")
HEIGHT_WORDS = ("height", "clearance", "hover", "lift")
"""A scalar length whose name has one of these is a height "higher" and "lower" change."""
RAISED_OFFSETS = ("place_offset", "pour_offset")
PLACEMENT_OFFSETS = ("place_offset", "slot_offset", "aside_offset", "pour_offset")
PHRASE_WORDS = phrase_words() | {"by", "much", "lot", "please", "it", "be", "should"}
"""Words of a feedback text that say how to change; the others narrow what changes."""
PARAMETER_PHRASES = (
    '"higher", "lower", "more force", "less force", "slower", "faster", "further left", '
    '"further right", "further forward", "further back" (optionally "by 5 cm", and words '
    "naming what to change)"
)


@dataclass(frozen=True)
class Change:
    """What one phrase asks for: its kind, direction and amount."""

    kind: str  # height | force | speed | shift
    sign: float
    amount: float | None = None
    axis: int | None = None


MOTION_VERBS = r"\b(?:move|put|place|release|drop)\b"
"""A verb before a horizontal direction asks for a shift ("put it to the left")."""


def _shift(t: str) -> Change | None:
    """A horizontal shift: "further left", "a bit back", "too far right", "put it left"."""
    direction = find_direction(t, axes=(0, 1), need_more=True)
    verb = re.search(MOTION_VERBS, t)
    if direction is None and verb is not None:
        direction = find_direction(t[verb.end() :], axes=(0, 1))
    if direction is None:
        return None
    return Change("shift", direction.sign, find_amount(t, "length"), direction.axis)


def parse_change(text: str) -> Change | None:
    """The parameter change a feedback text asks for, or None if it asks for none
    (the phrase grammar of :mod:`common.lib.perception.phrases`)."""
    t = " ".join(normalise(text))
    adjustment = find_adjustment(t)
    if adjustment is not None and adjustment.kind == "force":
        return Change("force", adjustment.sign, find_amount(t, "force"))
    if adjustment is not None and adjustment.kind == "speed":
        return Change("speed", adjustment.sign)
    shift = _shift(t)
    if shift is not None:
        return shift
    vertical = find_direction(t, axes=(2,))
    if adjustment is not None or vertical is not None:
        sign = adjustment.sign if adjustment is not None else vertical.sign  # type: ignore[union-attr]
        return Change("height", sign, find_amount(t, "length"))
    return None


def _stem_tokens(name: str, labels: list[str]) -> set[str]:
    """The words of a placeholder's stem: its name without a trailing object slug."""
    for label in sorted(labels, key=len, reverse=True):
        tail = "_" + slug(label)
        if name.endswith(tail):
            return set(name[: -len(tail)].split("_"))
    return set(name.split("_"))


def _object_of(name: str, labels: list[str]) -> str | None:
    for label in sorted(labels, key=len, reverse=True):
        if name.endswith("_" + slug(label)):
            return label
    return None


def _targets(change: Change, skill: LiftedSkill, feedback: str, labels: list[str]) -> list[str]:
    """The placeholders a change applies to (see the module docstring)."""
    quantity = {"height": "length", "shift": "length", "force": "force"}.get(change.kind)
    eligible = [
        spec
        for spec in skill.parameters
        if (quantity and spec.quantity == quantity)
        or (change.kind == "speed" and spec.quantity in ("speed", "time"))
    ]
    if change.kind == "shift":
        eligible = [spec for spec in eligible if spec.shape == "vector3"]
    if change.kind == "height":  # an offset's z, or a length that is a height (not a width)
        eligible = [
            spec
            for spec in eligible
            if spec.shape == "vector3" or any(word in spec.name for word in HEIGHT_WORDS)
        ]
    words = {w for w in normalise(feedback) if w not in PHRASE_WORDS and len(w) > 2}
    objects = {label for label in labels if set(words_of(label)) & words}
    by_stem = [s.name for s in eligible if words & _stem_tokens(s.name, labels)]
    if by_stem:
        chosen = by_stem
    elif change.kind in ("force", "speed"):
        chosen = [s.name for s in eligible]
    else:
        stems = HEIGHT_STEMS + RAISED_OFFSETS if change.kind == "height" else PLACEMENT_OFFSETS
        chosen = [s.name for s in eligible if s.name.startswith(stems)]
    if objects:
        narrowed = [n for n in chosen if _object_of(n, labels) in objects]
        chosen = narrowed or chosen
    return chosen


def _si(value: ParameterValue, spec: ParameterSpec) -> object:
    """The value in SI, with vectors as lists (so that they can be changed)."""
    si = to_si(value, spec.quantity, spec.shape, f"${spec.name}")
    if isinstance(si, tuple):
        return list(si)
    if isinstance(si, list):
        return [list(v) if isinstance(v, tuple) else v for v in si]
    return si


def _scaled(value: object, factor: float) -> object:
    if isinstance(value, list):
        return [float(v) * factor for v in value]
    return float(value) * factor  # type: ignore[arg-type]


def _changed(value: object, change: Change, quantity: str) -> object:
    if change.kind == "height":
        step = change.sign * (change.amount or HEIGHT_STEP_M)
        if isinstance(value, list):
            return [value[0], value[1], max(0.0, value[2] + step)]
        return max(0.0, float(value) + step)  # type: ignore[arg-type]
    if change.kind == "shift":
        moved = list(value)  # type: ignore[call-overload]
        moved[change.axis or 0] += change.sign * (change.amount or SHIFT_STEP_M)
        return moved
    if change.kind == "force" and change.amount is not None:
        return float(value) + change.sign * change.amount  # type: ignore[arg-type]
    base = FORCE_FACTOR if change.kind == "force" else SPEED_FACTOR
    factor = base if change.sign > 0 else 1 / base
    return _scaled(value, 1 / factor if quantity == "time" else factor)


def _rounded(value: object) -> object:
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    return round(float(value), 5) if isinstance(value, int | float) else value


def refine_parameters(
    previous: ParameterAssignment,
    feedback: str,
    skill: LiftedSkill,
    labels: list[str] | None = None,
) -> ParameterAssignment:
    """``previous`` with exactly the placeholders the phrase targets changed."""
    change = parse_change(feedback)
    if change is None:
        raise AgentError(
            f"the heuristic parameter setter does not understand the feedback {feedback!r}; "
            f"it understands {PARAMETER_PHRASES}",
            hint="or set GTA2_AGENTS__PARAMETER_SETTER__PROVIDER to anthropic/openai/gemini, or "
            "edit a value directly with 'gta2 edit RUN --stage parameters name=value'",
        )
    targets = _targets(change, skill, feedback, labels or [])
    if not targets:
        raise AgentError(
            f"the feedback {feedback!r} asks for a {change.kind} change, but the skill has no "
            f"placeholder it applies to; placeholders: "
            + ", ".join(s.name for s in skill.parameters)
        )
    values = dict(previous.values)
    for name in targets:
        spec = skill.spec(name)
        if spec is None or name not in values:
            continue
        old = _si(values[name], spec)
        new = _rounded(_changed(old, change, spec.quantity))
        values[name] = ParameterValue(
            value=new,
            unit=SI_UNITS[spec.quantity],
            rationale=f"{values[name].rationale}; changed for feedback {feedback!r}".lstrip("; "),
        )
    return previous.model_copy(
        update={"values": values, "rationale": f"revised for feedback: {feedback}"}
    )


# --- object swaps (Skill Generator, Task Decomposer) -----------------------------------------


SWAP_WORDS = r"\b(other|instead|different|another|wrong)\b"
"""Words that ask for an object swap."""
IGNORED = ("table", "robot")


def _swap_phrase(tokens: tuple[str, ...], labels: list[str]) -> str | None:
    """The words naming the object in a swap request: the first mention after the swap
    word ("use the other nut" → "nut"), else the first mention ("the silver nut instead")."""
    mentions = find_mentions(tokens, labels, exclude=IGNORED)
    if not mentions:
        return None
    cue = re.search(SWAP_WORDS, " ".join(tokens))
    at = len(" ".join(tokens)[: cue.start()].split()) if cue else 0
    after = [m for m in mentions if m.start > at] or mentions
    return " ".join(tokens[after[0].start : after[0].end])


def _swap(feedback: str, labels: list[str], used: list[str], role: str) -> tuple[str, str]:
    """(old label, new label) for "use the other <object>" / "use the <label> instead"
    (:func:`common.lib.perception.labels.other_label`); an AgentError when the feedback asks
    for no swap or none is possible."""
    tokens = normalise(feedback)
    phrase = _swap_phrase(tokens, labels) if re.search(SWAP_WORDS, " ".join(tokens)) else None
    if phrase is None:
        understood = OBJECT_PHRASES
        if role == "task decomposer":
            understood += ' and "skip <word of a subtask name>"'
        raise AgentError(
            f"the heuristic {role} does not understand the feedback {feedback!r}; it "
            f"understands {understood}",
            hint=UNDERSTOOD_HINTS[role],
        )
    try:
        return other_label(phrase, used, labels)
    except GroundingError as exc:
        raise AgentError(
            f"the heuristic {role} cannot follow {feedback!r}: {exc.message}",
            hint="name the object to use by its label",
        ) from exc


def _replace_in(text: str, old: str, new: str) -> str:
    out = re.sub(rf"(?<![a-z0-9]){re.escape(slug(old))}(?![a-z0-9])", slug(new), text)
    return re.sub(rf"\b{re.escape(old)}\b", new, out, flags=re.IGNORECASE)


def _used_labels(texts: list[str], labels: list[str]) -> list[str]:
    joined = " ".join(texts).lower()
    found = [label for label in labels if slug(label) in joined or label.lower() in joined]
    return sorted(found, key=len, reverse=True)


OBJECT_PHRASES = '"use the other <object>", "use the <label> instead"'
UNDERSTOOD_HINTS = {
    "skill generator": "numbers (heights, forces, speeds) are the Parameter Setter's: send "
    "'higher', 'more force', … to --stage parameters",
    "task decomposer": "or set GTA2_AGENTS__TASK_DECOMPOSER__PROVIDER to anthropic/openai/gemini",
}


def refine_skill(previous: LiftedSkill, feedback: str, observation: Observation) -> LiftedSkill:
    """``previous`` with one object swapped for the other visible one of its kind."""
    labels = sorted(set(observation.labels.values()))
    data = previous.model_dump(mode="json")
    used = _used_labels([str(data)], labels)
    old, new = _swap(feedback, labels, used, "skill generator")
    return LiftedSkill.model_validate(_replace_tree(data, old, new))


def _replace_tree(node: object, old: str, new: str) -> object:
    """Every string in ``node`` with ``old`` swapped for ``new`` — except step names, which
    stay those of the decomposition."""
    if isinstance(node, dict):
        return {k: v if k == "subtask" else _replace_tree(v, old, new) for k, v in node.items()}
    if isinstance(node, list):
        return [_replace_tree(v, old, new) for v in node]
    if isinstance(node, str):
        return _replace_in(node, old, new)
    return node


def refine_decomposition(
    previous: Decomposition, feedback: str, observation: Observation
) -> Decomposition:
    """``previous`` with an object swapped, or the subtasks named in "skip …" dropped."""
    labels = sorted(set(observation.labels.values()))
    tokens = normalise(feedback)
    skip = re.search(r"\b(?:skip|remove|drop|no)\s+(\w+)", " ".join(tokens))
    if skip:
        word = skip.group(1)
        kept = [s for s in previous.subtasks if word not in s.name.split("_")]
        if kept and len(kept) < len(previous.subtasks):
            return previous.model_copy(update={"subtasks": kept})
    used = _used_labels([f"{s.name} {s.description}" for s in previous.subtasks], labels)
    old, new = _swap(feedback, labels, used, "task decomposer")
    subtasks = [
        Subtask(
            name=_replace_in(s.name, old, new), description=_replace_in(s.description, old, new)
        )
        for s in previous.subtasks
    ]
    return previous.model_copy(update={"subtasks": subtasks})
