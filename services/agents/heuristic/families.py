"""The task families the heuristic agents understand, and recognising one in an instruction.

Each family is a kind of task (DESIGN §8 has one scene per family) with the verbs that ask
for it and the words that point at it (objects, tools). :func:`recognise` scores every
family on the normalised instruction — a verb of the family scores 3, each cue word 1, a
family's own requirement (a destination for ``place``, a category and its complement for
``sort``…) must hold — and returns the best; no family scoring at least
:data:`MIN_SCORE` is an :class:`~common.contracts.errors.AgentError`
that lists what is understood and
how to configure an LLM provider instead.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from common.contracts.errors import AgentError
from common.lib.perception.labels import find_mentions
from common.lib.perception.words import CATEGORIES
from services.agents.heuristic.language import contains, normalise
from services.agents.heuristic.vocabulary import COMPLEMENT_WORDS

MIN_SCORE = 3.0
DESTINATION_WORDS = ("into", "in", "inside", "onto", "on", "to", "over")

Tokens = Sequence[str]


def _has_destination(tokens: Tokens, labels: Sequence[str]) -> bool:
    """Some ``into/in/onto/…`` is followed by a mention of a visible object."""
    mentions = find_mentions(tokens, labels, exclude=("table", "robot"))
    for i, token in enumerate(tokens):
        if token in DESTINATION_WORDS and any(m.start > i for m in mentions):
            return True
    return False


def _has_category_split(tokens: Tokens, labels: Sequence[str]) -> bool:
    del labels
    category = any(word in tokens for word in CATEGORIES)
    return category and any(word in COMPLEMENT_WORDS for word in tokens)


def _mentions_any(words: tuple[str, ...]) -> Callable[[Tokens, Sequence[str]], bool]:
    def check(tokens: Tokens, labels: Sequence[str]) -> bool:
        del labels
        return any(contains(tokens, w) for w in words)

    return check


@dataclass(frozen=True)
class Family:
    """A task family: how it is asked for, and an example of it."""

    name: str
    summary: str
    example: str
    verbs: tuple[str, ...]
    cues: tuple[str, ...]
    requires: Callable[[Tokens, Sequence[str]], bool] | None = None
    bonus: float = 0.0
    notes: tuple[str, ...] = field(default_factory=tuple)

    def score(self, tokens: Tokens, labels: Sequence[str]) -> float:
        """How well ``tokens`` ask for this family (0 when its requirement fails)."""
        if self.requires is not None and not self.requires(tokens, labels):
            return 0.0
        verb = 3.0 if any(contains(tokens, v) for v in self.verbs) else 0.0
        cues = sum(1.0 for c in self.cues if contains(tokens, c))
        if verb == 0.0 and cues < 2.0:
            return 0.0
        return verb + cues + self.bonus


FAMILIES: tuple[Family, ...] = (
    Family(
        "sort",
        "put the objects of a category into one container and the others into another",
        "Put the fruits into the white bowl, the others into the pink container",
        ("put", "place", "sort", "separate", "go", "move", "divide", "organise", "organize"),
        ("fruit", "bowl", "container"),
        requires=_has_category_split,
        bonus=3.0,
    ),
    Family(
        "pour",
        "grasp a cup (by its handle) and pour its contents into a container",
        "Grasp the cup by the handle and gently pour into the box",
        ("pour", "empty", "decant", "tip"),
        ("cup", "mug", "content", "bead", "handle"),
    ),
    Family(
        "close_drawer",
        "push an open drawer shut",
        "Close the drawer",
        ("close", "shut", "closed", "push in", "slide in"),
        ("drawer", "cabinet"),
        requires=_mentions_any(("drawer",)),
        bonus=0.5,
    ),
    Family(
        "place",
        "pick an object up and put it into or onto another (over a wall if one is in the way)",
        "Put the ball into the basket",
        (
            "put",
            "place",
            "drop",
            "set",
            "move",
            "bring",
            "transfer",
            "toss",
            "throw",
            "deposit",
            "insert",
            "stow",
            "load",
            "get",
        ),
        ("basket", "drawer", "bin", "wall"),
        requires=_has_destination,
        bonus=1.0,
    ),
    Family(
        "pick_up",
        "pick an object up and hold it up (answering a phone lifts its handset)",
        "Pick up the phone call",
        ("pick up", "pick", "answer", "lift", "raise", "take", "grab", "hold up", "grasp"),
        ("phone", "handset", "call", "receiver", "telephone"),
    ),
    Family(
        "iron",
        "press the iron in hand along a flat piece of cloth from one end to the other",
        "Iron the tie",
        ("iron", "smooth", "press", "run"),
        ("tie", "iron", "cloth", "shirt"),
    ),
    Family(
        "erase",
        "wipe a scribble off a board with the eraser in hand, pressing on the board",
        "Erase the red scribble",
        ("erase", "wipe", "clean", "rub", "scrub", "remove", "rub out"),
        ("scribble", "mark", "board", "whiteboard", "eraser", "drawing", "marking"),
    ),
    Family(
        "press_button",
        "press a button (starting an appliance presses its start button)",
        "Start the microwave",
        ("start", "press", "push", "turn on", "switch on", "activate", "hit", "operate", "run"),
        ("button", "microwave", "switch", "start button"),
        requires=_mentions_any(("button", "microwave", "switch", "oven", "start")),
    ),
    Family(
        "fix_typo",
        "swap the wrong letter block of a word for the right one lying aside",
        "Fix the typo",
        ("fix", "correct", "swap", "repair", "replace", "exchange", "spell"),
        ("typo", "spelling", "misspelled", "misspelling", "letter", "word", "wrong", "block"),
        requires=_mentions_any(("typo", "spelling", "misspelled", "misspelling", "letter")),
        bonus=1.0,
    ),
    Family(
        "unscrew",
        "turn a nut counter-clockwise off its bolt",
        "Unscrew the black nut",
        ("unscrew", "loosen", "turn", "rotate", "twist", "undo", "remove"),
        ("nut", "bolt", "screw", "counter clockwise", "anticlockwise", "off"),
        requires=_mentions_any(("nut", "bolt", "screw", "unscrew")),
    ),
    Family(
        "cut",
        "cut through an object on a board with the knife in hand",
        "Cut the dough with the knife in hand",
        ("cut", "slice", "chop", "halve", "split", "divide"),
        ("knife", "dough", "blade", "through", "two"),
    ),
    Family(
        "sweep",
        "sweep every trash piece into the dustpan with the brush in hand",
        "Sweep the trash into the dustpan",
        ("sweep", "brush"),
        ("trash", "rubbish", "dustpan", "dust", "dirt", "broom"),
        bonus=0.5,
    ),
)
"""The families, in tie-break order."""

FAMILY_NAMES: tuple[str, ...] = tuple(f.name for f in FAMILIES)


def family_named(name: str) -> Family:
    """The family called ``name``."""
    for family in FAMILIES:
        if family.name == name:
            return family
    raise AgentError(f"unknown task family {name!r}; known: {', '.join(FAMILY_NAMES)}")


def understood() -> str:
    """The families understood, one line each with an example (for error messages)."""
    return "\n".join(f'- {f.name}: {f.summary} (e.g. "{f.example}")' for f in FAMILIES)


LLM_HINT = (
    "To handle other instructions, give this role a language model: set "
    "GTA2_AGENTS__{ROLE}__PROVIDER=anthropic and ANTHROPIC_API_KEY (and "
    "GTA2_AGENTS__{ROLE}__MODEL), or GTA2_AGENTS__{ROLE}__PROVIDER=openai with OPENAI_API_KEY "
    "and GTA2_AGENTS__{ROLE}__MODEL (GTA2_AGENTS__{ROLE}__BASE_URL for a local server such "
    "as vLLM or Ollama), or GTA2_AGENTS__{ROLE}__PROVIDER=gemini with GEMINI_API_KEY."
)


def unknown_instruction(instruction: str, role: str, reason: str = "") -> AgentError:
    """The documented error for an instruction the heuristic agents do not handle."""
    why = f" ({reason})" if reason else ""
    return AgentError(
        f"the heuristic {role.replace('_', ' ')} does not understand the instruction "
        f"{instruction!r}{why}. It understands these task families and their paraphrases:\n"
        f"{understood()}",
        hint=LLM_HINT.replace("{ROLE}", role.upper()),
    )


@dataclass(frozen=True)
class Recognised:
    """A family recognised in an instruction, with its normalised tokens."""

    family: Family
    tokens: tuple[str, ...]
    score: float


def recognise(instruction: str, labels: Sequence[str], role: str = "task_decomposer") -> Recognised:
    """The family ``instruction`` asks for (see the module docstring)."""
    tokens = normalise(instruction)
    scored = [
        (family.score(tokens, labels), index, family) for index, family in enumerate(FAMILIES)
    ]
    best_score, _, best = max(scored, key=lambda s: (s[0], -s[1]))
    if best_score < MIN_SCORE:
        asked = [f.name for f in FAMILIES if any(contains(tokens, v) for v in f.verbs)]
        visible = ", ".join(label for label in labels if label not in ("table", "robot"))
        reason = "no task family matches its words"
        if asked:
            reason = (
                f"it reads like {' or '.join(asked[:3])}, but names no visible object where "
                f"one is needed; visible objects: {visible or 'none'}"
            )
        raise unknown_instruction(instruction, role, reason)
    return Recognised(best, tokens, best_score)
