"""Reading a decomposition's subtasks: which action each asks for, on which visible objects.

A subtask is read from its name (``move_ball_over_basket``) and its description. The action
is the first phrase of :data:`ACTIONS` found in the name — phrases of several words first —
or else in the description; the objects are the visible labels the name and description
mention (:func:`.language.find_mentions`), in order. What an action means can depend on what
the robot holds (``lower`` while holding = put down, otherwise = descend to grasp); the Skill
Generator decides that.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

from common.contracts.skill import Subtask
from common.lib.perception.labels import find_mentions
from services.agents.heuristic.language import normalise

ACTIONS: MappingProxyType[str, tuple[str, ...]] = MappingProxyType(
    {
        "regrip": ("turn back", "release and turn back", "rewind", "regrip", "regrasp"),
        "lift_over": ("lift over", "raise over", "lift above", "raise above", "clear"),
        "upright": ("return upright", "upright", "untilt", "level", "straighten", "turn upright"),
        "grasp": ("close gripper", "close on", "grasp", "grip", "grab", "pinch", "seize"),
        "release": ("open gripper", "let go", "release", "ungrasp", "open", "drop"),
        "retreat": ("back off", "move away", "retreat", "withdraw", "leave", "go home", "home"),
        "contact": ("make contact", "contact", "touch", "lower onto", "press onto", "place onto"),
        "approach": ("approach", "hover", "position", "go to", "move to", "move above", "reach"),
        "descend": ("descend", "reach down", "move down", "go down"),
        "lift": ("lift", "raise", "pick up", "elevate"),
        "carry": ("carry", "transport", "bring", "transfer", "move"),
        "lower": ("lower", "put down", "set down", "place", "put", "insert"),
        "push": ("push", "shut", "slide", "close"),
        "press": ("press", "poke", "hit", "click"),
        "wipe": ("erase", "wipe", "rub", "scrub", "clean", "spiral"),
        "iron": ("iron", "smooth", "run along", "slide along"),
        "cut": ("cut", "slice", "chop"),
        "gather": ("gather",),
        "sweep": ("sweep", "brush"),
        "turn": ("turn", "rotate", "unscrew", "twist", "loosen"),
        "pour": ("pour", "tilt", "tip", "empty"),
        "align": ("align", "orient"),
    }
)
"""Canonical action → the phrases that ask for it (checked in this order)."""


@dataclass(frozen=True)
class ReadSubtask:
    """A subtask as the Skill Generator reads it."""

    name: str
    description: str
    action: str | None
    objects: tuple[str, ...]
    tokens: tuple[str, ...]

    def mentions(self, word: str) -> bool:
        """True if the name or description contains ``word``."""
        return word in self.tokens


def _phrases() -> list[tuple[tuple[str, ...], str]]:
    pairs = [(tuple(p.split()), action) for action, ps in ACTIONS.items() for p in ps]
    order = {action: i for i, action in enumerate(ACTIONS)}
    return sorted(pairs, key=lambda pair: (-len(pair[0]), order[pair[1]]))


def _gapped(tokens: tuple[str, ...], phrase: tuple[str, ...], gap: int = 3) -> int:
    """Index where ``phrase`` starts in ``tokens``, its words at most ``gap`` apart, or -1."""
    for start, token in enumerate(tokens):
        if token != phrase[0]:
            continue
        position, ok = start, True
        for word in phrase[1:]:
            window = tokens[position + 1 : position + 1 + gap]
            if word not in window:
                ok = False
                break
            position = position + 1 + window.index(word)
        if ok:
            return start
    return -1


def action_of(tokens: tuple[str, ...]) -> str | None:
    """The canonical action asked for by ``tokens`` (earliest match, longer phrases first)."""
    best: tuple[int, int, str] | None = None
    for phrase, action in _phrases():
        index = _gapped(tokens, phrase)
        if index < 0:
            continue
        key = (index, -len(phrase), action)
        if best is None or key < best:
            best = key
    return best[2] if best else None


def read_subtask(subtask: Subtask, labels: tuple[str, ...]) -> ReadSubtask:
    """Action and objects of one subtask (labels ``table`` and ``robot`` are ignored)."""
    name_tokens = normalise(subtask.name.replace("_", " "))
    text_tokens = normalise(subtask.description)
    action = action_of(name_tokens) or action_of(text_tokens)
    objects = [
        m.label
        for m in find_mentions(name_tokens, labels, exclude=("table", "robot"))
        + find_mentions(text_tokens, labels, exclude=("table", "robot"))
    ]
    return ReadSubtask(
        name=subtask.name,
        description=subtask.description,
        action=action,
        objects=tuple(dict.fromkeys(objects)),
        tokens=name_tokens + text_tokens,
    )
