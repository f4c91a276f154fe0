"""The words of feedback phrases: amounts with units, directions, more or less of something.

One grammar for everything that reads a person's correction ("2 cm further left", "is 3 cm
too far forward", "higher", "more force", "slower"): the heuristic agents' Parameter Setter
and the Vision Module's geometric feedback build their sentences from these pieces.

* **Amounts**: a number and a unit of the quantity (``2 cm``, ``15 mm``, ``3 N``; units and
  their SI factors come only from :mod:`common.contracts.units`), or ``by <number>`` in the
  SI unit.
* **Directions** are the robot's, in its base frame: left = +y, right = −y, forward / front /
  away / further out = +x, back / backward / toward the robot / closer = −x, up / higher /
  raise = +z, down / lower = −z (``the`` may stand between the words). "too" (or "too far")
  before a direction turns it round: "too far left" asks for a move to the right, "too low"
  for one up.
* **Adjustments**: more or less force ("harder", "softer", …), speed ("slower", "faster",
  "too fast", …) and height ("more clearance", "less clearance").
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from types import MappingProxyType

from common.contracts.skill import Quantity
from common.contracts.units import SI_UNITS, UNIT_FACTORS

_X, _Y, _Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
_NX, _NY, _NZ = (-1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, -1.0)

DIRECTIONS: MappingProxyType[str, tuple[float, float, float]] = MappingProxyType(
    {
        "left": _Y,
        "right": _NY,
        "forward": _X,
        "forwards": _X,
        "front": _X,
        "away": _X,
        "away from robot": _X,
        "further out": _X,
        "back": _NX,
        "backward": _NX,
        "backwards": _NX,
        "toward robot": _NX,
        "towards robot": _NX,
        "closer": _NX,
        "up": _Z,
        "higher": _Z,
        "high": _Z,
        "raise": _Z,
        "down": _NZ,
        "lower": _NZ,
        "low": _NZ,
    }
)
"""Direction phrase (articles left out) → unit vector in the robot base frame."""

MORE_WORDS = ("further", "farther", "more", "a bit", "bit", "a little", "little", "to the")
"""Words before a direction that ask for a move that way ("further left", "a bit back")."""


def _phrase_pattern(phrase: str) -> str:
    return r"\s+(?:the\s+)?".join(re.escape(word) for word in phrase.split())


DIRECTION_PATTERN = "|".join(
    _phrase_pattern(p) for p in sorted(DIRECTIONS, key=lambda p: (-len(p), p))
)
"""Regular expression (no groups) of every direction phrase, longest first."""
_MORE = "|".join(_phrase_pattern(w) for w in MORE_WORDS)
DIRECTION_PHRASE = rf"(?:(?:(?P<too>too(?:\s+far)?)|{_MORE})\s+)*(?P<dir>{DIRECTION_PATTERN})"
"""Regular expression of a direction with the words that may lead it ("a bit further left",
"too far forward"): groups ``too`` (set when it is turned round) and ``dir``."""


def direction_vector(phrase: str, *, too: bool = False) -> tuple[float, float, float]:
    """The base-frame unit vector of a direction phrase (matched by
    :data:`DIRECTION_PATTERN`); ``too`` turns it round. Unknown phrases raise KeyError."""
    words = [w for w in phrase.lower().split() if w != "the"]
    vector = DIRECTIONS[" ".join(words)]
    return tuple(-c for c in vector) if too else vector  # type: ignore[return-value]


@dataclass(frozen=True)
class Direction:
    """A direction found in a phrase: its words and base-frame vector ("too" applied)."""

    phrase: str
    vector: tuple[float, float, float]
    too: bool = False

    @property
    def axis(self) -> int:
        """The base axis it runs along (0 = x, 1 = y, 2 = z)."""
        return max(range(3), key=lambda i: abs(self.vector[i]))

    @property
    def sign(self) -> float:
        return 1.0 if self.vector[self.axis] > 0 else -1.0


def find_direction(
    text: str, *, axes: tuple[int, ...] = (0, 1, 2), need_more: bool = False
) -> Direction | None:
    """The first direction along one of ``axes`` in ``text`` (lower case); with
    ``need_more``, only one asked for by a word of :data:`MORE_WORDS` or "too"."""
    for match in re.finditer(rf"\b{DIRECTION_PHRASE}\b", text):
        too = bool(match["too"])
        found = Direction(match["dir"], direction_vector(match["dir"], too=too), too)
        led = match.start("dir") > match.start()
        if found.axis in axes and (led or not need_more):
            return found
    return None


def amount_pattern(quantity: Quantity) -> str:
    """Regular expression of ``<number> <unit>`` for the units of ``quantity``: groups ``n``
    and ``unit``."""
    units = sorted(UNIT_FACTORS[quantity], key=lambda u: (-len(u), u))
    alternatives = "|".join(re.escape(u) for u in units)
    return rf"(?P<n>-?\d+(?:\.\d+)?)\s*(?P<unit>{alternatives})(?![a-z0-9/])"


def to_si_amount(number: str, unit: str | None, quantity: Quantity) -> float:
    """``number`` written in ``unit`` (the SI unit when None) as an SI value of ``quantity``."""
    factors = UNIT_FACTORS[quantity]
    return float(number) * factors[unit if unit is not None else SI_UNITS[quantity]]


def find_amount(text: str, quantity: Quantity) -> float | None:
    """The amount of ``quantity`` in ``text`` (SI): ``by <number> [unit]`` or the first
    ``<number> <unit>`` with a unit of that quantity; None when there is none."""
    by = re.search(r"\bby\s+(-?\d+(?:\.\d+)?)\s*([a-z/%]+)?", text, flags=re.IGNORECASE)
    if by:
        unit = by.group(2)
        if unit is not None and unit not in UNIT_FACTORS[quantity]:
            return None
        return to_si_amount(by.group(1), unit, quantity)
    found = re.search(amount_pattern(quantity), text)
    return to_si_amount(found["n"], found["unit"], quantity) if found else None


ADJUSTMENTS: tuple[tuple[str, float, tuple[str, ...]], ...] = (
    ("force", 1.0, ("more force", "harder", "firmer", "stronger", "more pressure")),
    ("force", -1.0, ("less force", "softer", "gentler", "lighter", "less pressure")),
    ("speed", -1.0, ("slower", "more slowly", "too fast")),
    ("speed", 1.0, ("faster", "quicker", "more quickly", "too slow")),
    ("height", 1.0, ("more clearance",)),
    ("height", -1.0, ("less clearance",)),
)
"""(what changes, sign, the phrases that ask for it), checked in this order."""


@dataclass(frozen=True)
class Adjustment:
    """More (+1) or less (−1) of a force, a speed or a height."""

    kind: str
    sign: float
    phrase: str


def find_adjustment(text: str) -> Adjustment | None:
    """The first adjustment of :data:`ADJUSTMENTS` that ``text`` (lower case) asks for."""
    for kind, sign, phrases in ADJUSTMENTS:
        for phrase in phrases:
            if re.search(rf"\b{_phrase_pattern(phrase)}\b", text):
                return Adjustment(kind, sign, phrase)
    return None


def phrase_words() -> frozenset[str]:
    """Every word of the grammar (directions, their lead words, adjustments): the words of a
    feedback text that say how to change, not what."""
    phrases = [*DIRECTIONS, *MORE_WORDS, "too far"]
    phrases += [p for _, _, group in ADJUSTMENTS for p in group]
    return frozenset(word for phrase in phrases for word in phrase.split())
