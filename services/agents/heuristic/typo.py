"""Reading a word of letter blocks and finding its typo, from the observation.

Letter blocks are labelled ``… block <X>``: a detector that reads letters says ``letter block
X``; one that says only ``block`` has its instances named by the letter the perception library
reads from their pixels (``block X``, :mod:`common.lib.perception.instances`), or numbered
(``block 2``) where no letter could be read with confidence — then the typo is found only if
every letter such a block could carry leads to the same swap (:func:`find_typo`), and otherwise
the error names those blocks. The blocks standing in a row (footprint centres off the row's
line by less than a block's observed width) spell a word read left to right as the camera sees
it — along world +y; the block lying away from the row is the spare. The typo is the row letter
whose replacement by the spare's letter gives an English word (:mod:`common.lib.lexicon`, a
general dictionary); when several replacements give words, the commonest wins.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass

import numpy as np

from common.contracts.errors import AgentError
from common.lib.lexicon import occurrences, swapped
from common.lib.perception.glyphs import LETTERS
from common.lib.perception.words import head_noun
from services.agents.heuristic.measure import SceneMeasure

LETTER_BLOCK = re.compile(r"(?:^|\s)block\s+([a-z])$", re.IGNORECASE)


@dataclass(frozen=True)
class Typo:
    """The row's labels in reading order, the wrong block, the spare, the word meant and the
    row as read."""

    row: tuple[str, ...]
    wrong: str
    spare: str
    word: str
    shown: str
    """The row's letters as read, ``?`` for a block whose letter could not be read."""

    @property
    def index(self) -> int:
        """Position of the wrong block in the row."""
        return self.row.index(self.wrong)

    @property
    def neighbour(self) -> str:
        """The row block next to the wrong one (the left one unless the typo comes first)."""
        i = self.index
        return self.row[i - 1] if i > 0 else self.row[i + 1]

    @property
    def neighbour_side(self) -> str:
        """Where the wrong block stands relative to its neighbour, as the camera sees it."""
        return "right" if self.index > 0 else "left"


def letter_of(label: str) -> str:
    """``"letter block t"``, ``"block T"`` → ``"T"``; ``""`` for a block without a letter."""
    found = LETTER_BLOCK.search(label.strip())
    return found.group(1).upper() if found else ""


MAX_UNREAD = 2
"""Blocks whose letter could not be read that the typo may still be found around: the
letters they could carry are tried (26 each)."""


def find_typo(measure: SceneMeasure, instruction: str = "") -> Typo:
    """The typo of the word of letter blocks in view (see the module docstring).

    A block whose letter could not be read is no guess: every letter it could carry is tried,
    and the typo is found only when all the readings that make a misspelled row (no word as
    it stands) and a fix agree on which block to swap for the spare."""
    blocks = [label for label in measure.labels if head_noun(label) == "block" or letter_of(label)]
    unread = [label for label in blocks if not letter_of(label)]
    read = sorted(label for label in blocks if letter_of(label))
    if len(blocks) < 3:
        raise AgentError(
            f"fixing a typo needs a word of letter blocks; visible letter blocks: "
            f"{', '.join(blocks) or 'none'}"
        )
    centres = {label: measure.size(label).center for label in blocks}
    xs = np.array([centres[label][0] for label in blocks])
    line_x = float(np.median(xs))
    tolerance = float(np.median([measure.size(label).width_m for label in blocks]))
    row = [label for label in blocks if abs(centres[label][0] - line_x) < tolerance]
    spares = [label for label in blocks if label not in row]
    if len(spares) != 1:
        raise AgentError(
            f"expected one letter block lying aside from the row, found {len(spares)}: "
            f"{', '.join(spares) or 'none'} (row: {', '.join(row)})"
        )
    row.sort(key=lambda label: centres[label][1])
    spare = spares[0]
    unsure = AgentError(
        f"the letters on {', '.join(sorted(unread))} could not be read with confidence "
        f"(read: {', '.join(read) or 'none'}), and the letters read do not tell the typo "
        "whatever they are; I do not guess a letter",
        hint="give the camera a clearer view of the blocks' tops, or name the letters "
        "with an edit of the decomposition",
    )
    if len(unread) > MAX_UNREAD:
        raise unsure
    fixes: dict[int, list[tuple[int, str]]] = {}
    for letters in itertools.product(LETTERS, repeat=len(unread)):
        reading = dict(zip(unread, letters, strict=True))
        shown = "".join(letter_of(label) or reading[label] for label in row)
        if unread and occurrences(shown) > 0:
            continue  # this reading would leave no typo in the row
        fix = _commonest_fix(shown, letter_of(spare) or reading[spare])
        if fix is not None:
            fixes.setdefault(fix[1], []).append((fix[0], fix[2]))
    if len(fixes) > 1 or (unread and not fixes):
        raise unsure
    if not fixes:
        shown = "".join(letter_of(label) for label in row)
        raise AgentError(
            f"the row reads {shown!r} and the spare block is {letter_of(spare)!r}, but no "
            f"single swap gives a word I know{' for ' + repr(instruction) if instruction else ''}",
            hint="check the letters read from the blocks, or use an LLM provider for the "
            "Task Decomposer",
        )
    ((index, words),) = fixes.items()
    shown = "".join(letter_of(label) or "?" for label in row)
    return Typo(row=tuple(row), wrong=row[index], spare=spare, word=min(words)[1], shown=shown)


def _commonest_fix(shown: str, letter: str) -> tuple[int, int, str] | None:
    """(−occurrences, index, word) of the commonest word that putting ``letter`` at one
    position of ``shown`` makes, or None."""
    candidates = []
    for i in range(len(shown)):
        word = swapped(shown, i, letter)
        if word != shown and occurrences(word) > 0:
            candidates.append((-occurrences(word), i, word))
    return min(candidates) if candidates else None
