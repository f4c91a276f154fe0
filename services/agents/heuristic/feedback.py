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
robot = −x. "by 5 cm", "2 mm", "3 N" set the amount. Words naming a placeholder, a step or an
object ("lift", "release", "the ball") narrow the change to the placeholders whose names or
descriptions contain them: "lift the ball higher before moving" changes only
``lift_height``.

Skill Generator and Task Decomposer: "use the other <object>" (or "use the <label>
instead") swaps the object everywhere for the other visible object of that kind (the
black nut for the silver nut); the decomposer also takes "skip <word>" (drops the subtasks
whose names contain the word). Anything else is an AgentError listing these phrases.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from common.contracts.errors import AgentError
from common.contracts.observation import Observation
from common.contracts.skill import (
    Decomposition,
    LiftedSkill,
    ParameterAssignment,
    ParameterValue,
    Subtask,
)
from common.contracts.units import unit_factor
from services.agents.heuristic.language import normalise, slug, words_of

HEIGHT_STEP_M, SHIFT_STEP_M, FORCE_FACTOR, SPEED_FACTOR = 0.03, 0.02, 1.5, 1.5
HEIGHT_STEMS = ("lift_height", "pickup_height", "wall_clearance", "hover_height")
RAISED_OFFSETS = ("place_offset", "pour_offset")
PLACEMENT_OFFSETS = ("place_offset", "slot_offset", "aside_offset", "pour_offset")
DIRECTIONS = {
    "left": (1, 1.0),
    "right": (1, -1.0),
    "forward": (0, 1.0),
    "away": (0, 1.0),
    "further out": (0, 1.0),
    "back": (0, -1.0),
    "backward": (0, -1.0),
    "toward robot": (0, -1.0),
    "closer": (0, -1.0),
}
PHRASE_WORDS = frozenset(
    (
        "higher",
        "lower",
        "raise",
        "more",
        "less",
        "force",
        "harder",
        "firmer",
        "softer",
        "gentler",
        "lighter",
        "slower",
        "faster",
        "quicker",
        "slowly",
        "quickly",
        "further",
        "farther",
        "left",
        "right",
        "forward",
        "back",
        "backward",
        "away",
        "toward",
        "closer",
        "by",
        "clearance",
        "bit",
        "little",
        "much",
        "lot",
        "please",
        "it",
        "be",
        "should",
        "too",
    )
)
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


def _amount(text: str, quantity: str) -> float | None:
    match = re.search(r"by\s+(-?\d+(?:\.\d+)?)\s*([a-zA-Z/]+)?", text) or re.search(
        r"(-?\d+(?:\.\d+)?)\s*(cm|mm|m|n)\b", text
    )
    if not match:
        return None
    value, unit = float(match.group(1)), match.group(2) or ("m" if quantity == "length" else "N")
    if quantity == "force" and unit.lower() == "n":
        unit = "N"
    try:
        return value * unit_factor(unit, quantity)  # type: ignore[arg-type]
    except Exception:
        return None


_SIMPLE: tuple[tuple[str, str, float, str | None], ...] = (
    (r"\b(more force|harder|firmer|stronger|more pressure)\b", "force", 1.0, "force"),
    (r"\b(less force|softer|gentler|lighter|less pressure)\b", "force", -1.0, "force"),
    (r"\b(slower|more slowly|too fast)\b", "speed", -1.0, None),
    (r"\b(faster|quicker|more quickly|too slow)\b", "speed", 1.0, None),
)
_HEIGHTS: tuple[tuple[str, float], ...] = (
    (r"\b(higher|raise|more clearance|too low)\b", 1.0),
    (r"\b(lower|too high|less clearance)\b", -1.0),
)


def _shift(t: str) -> Change | None:
    for phrase, (axis, sign) in DIRECTIONS.items():
        if re.search(rf"\b(further|farther|more|bit|little)\s+{phrase}\b", t) or re.search(
            rf"\b(move|put|place|release|drop)\b.*\b{phrase}\b", t
        ):
            return Change("shift", sign, _amount(t, "length"), axis)
    return None


def parse_change(text: str) -> Change | None:
    """The parameter change a feedback text asks for, or None if it asks for none."""
    t = " ".join(normalise(text))
    for pattern, kind, sign, quantity in _SIMPLE:
        if re.search(pattern, t):
            return Change(kind, sign, _amount(t, quantity) if quantity else None)
    shift = _shift(t)
    if shift is not None:
        return shift
    for pattern, sign in _HEIGHTS:
        if re.search(pattern, t):
            return Change("height", sign, _amount(t, "length"))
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


def _si(value: ParameterValue, quantity: str) -> object:
    factor = unit_factor(value.unit, quantity) if value.unit not in ("", "1") else 1.0  # type: ignore[arg-type]
    if isinstance(value.value, list):
        return [[c * factor for c in v] if isinstance(v, list) else v * factor for v in value.value]
    return value.value * factor if isinstance(value.value, int | float) else value.value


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


SI_UNIT = {"length": "m", "force": "N", "speed": "m/s", "time": "s", "angle": "rad"}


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
            hint="or set GTA2_AGENTS__PARAMETER_SETTER__PROVIDER to anthropic/openai, or "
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
        old = _si(values[name], spec.quantity)
        new = _rounded(_changed(old, change, spec.quantity))
        values[name] = ParameterValue(
            value=new,
            unit=SI_UNIT.get(spec.quantity, values[name].unit),
            rationale=f"{values[name].rationale}; changed for feedback {feedback!r}".lstrip("; "),
        )
    return previous.model_copy(
        update={"values": values, "rationale": f"revised for feedback: {feedback}"}
    )


# --- object swaps (Skill Generator, Task Decomposer) -----------------------------------------


def _swap(feedback: str, labels: list[str], used: list[str]) -> tuple[str, str] | None:
    """(old label, new label) for "use the other <object>" / "use the <label> instead"."""
    tokens = normalise(feedback)
    text = " ".join(tokens)
    if not re.search(r"\b(other|instead|different|another|wrong)\b", text):
        return None
    named = [label for label in labels if set(words_of(label)) & set(tokens)]
    for old in used:
        heads = set(words_of(old))
        others = [
            label
            for label in labels
            if label != old and label not in ("table", "robot") and heads & set(words_of(label))
        ]
        wanted = [label for label in others if label in named and label not in used]
        candidates = wanted or others
        if candidates and (not named or old in named or wanted or heads & set(tokens)):
            return old, candidates[0]
    return None


def _asks_swap(feedback: str) -> bool:
    return bool(re.search(r"\b(other|instead|different|another)\b", " ".join(normalise(feedback))))


def _replace_in(text: str, old: str, new: str) -> str:
    out = re.sub(rf"(?<![a-z0-9]){re.escape(slug(old))}(?![a-z0-9])", slug(new), text)
    return re.sub(rf"\b{re.escape(old)}\b", new, out, flags=re.IGNORECASE)


def _used_labels(texts: list[str], labels: list[str]) -> list[str]:
    joined = " ".join(texts).lower()
    found = [label for label in labels if slug(label) in joined or label.lower() in joined]
    return sorted(found, key=len, reverse=True)


OBJECT_PHRASES = '"use the other <object>", "use the <label> instead"'


def refine_skill(previous: LiftedSkill, feedback: str, observation: Observation) -> LiftedSkill:
    """``previous`` with one object swapped for the other visible one of its kind."""
    labels = sorted(set(observation.labels.values()))
    data = previous.model_dump(mode="json")
    used = _used_labels([str(data)], labels)
    swap = _swap(feedback, labels, used)
    if swap is None and _asks_swap(feedback):
        raise _no_swap(feedback, labels, used, "skill generator")
    if swap is None:
        raise AgentError(
            f"the heuristic skill generator does not understand the feedback {feedback!r}; it "
            f"understands {OBJECT_PHRASES}",
            hint="numbers (heights, forces, speeds) are the Parameter Setter's: send "
            "'higher', 'more force', … to --stage parameters",
        )
    old, new = swap
    return LiftedSkill.model_validate(_replace_tree(data, old, new))


def _no_swap(feedback: str, labels: list[str], used: list[str], role: str) -> AgentError:
    kinds = ", ".join(used) or "none"
    return AgentError(
        f"the heuristic {role} cannot follow {feedback!r}: no other visible object of the same "
        f"kind as the ones used ({kinds}); visible: "
        + ", ".join(label for label in labels if label not in ("table", "robot")),
        hint="name the object to use by its label",
    )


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
    swap = _swap(feedback, labels, used)
    if swap is None and _asks_swap(feedback):
        raise _no_swap(feedback, labels, used, "task decomposer")
    if swap is None:
        raise AgentError(
            f"the heuristic task decomposer does not understand the feedback {feedback!r}; it "
            f'understands {OBJECT_PHRASES} and "skip <word of a subtask name>"',
            hint="or set GTA2_AGENTS__TASK_DECOMPOSER__PROVIDER to anthropic/openai",
        )
    old, new = swap
    subtasks = [
        Subtask(
            name=_replace_in(s.name, old, new), description=_replace_in(s.description, old, new)
        )
        for s in previous.subtasks
    ]
    return previous.model_copy(update={"subtasks": subtasks})
