"""General English, from a package: the dictionary of ``pyspellchecker`` (word → how often it
occurs in its English corpus).

The heuristic Task Decomposer reads a word of letter blocks with it (the commonest word a
one-letter fix gives wins); the letter-block scene, like a person setting the task up, only
shows typos whose one-letter fix spells a *common* word at exactly one position. Neither owns
the list, so the scene cannot hand the agents its answer. Words are upper case.
"""

from __future__ import annotations

from functools import cache

from spellchecker import SpellChecker

COMMON_OCCURRENCES = 1000
"""A word occurring at least this often in the package's corpus counts as common English
(about the 19 000 commonest words: every word a child spells with letter blocks)."""


@cache
def _occurrences() -> dict[str, int]:
    """Word (upper case, letters only) → occurrences in the package's English corpus."""
    counts = SpellChecker(language="en").word_frequency.dictionary
    return {word.upper(): int(n) for word, n in counts.items() if word.isalpha()}


def occurrences(text: str) -> int:
    """How often ``text`` (any case) occurs in the corpus; 0 for a non-word."""
    return _occurrences().get(text.upper(), 0)


def is_word(text: str) -> bool:
    """True if ``text`` (any case) is an English word at all, however rare."""
    return occurrences(text) > 0


def is_common_word(text: str) -> bool:
    """True if ``text`` (any case) is common English (:data:`COMMON_OCCURRENCES`)."""
    return occurrences(text) >= COMMON_OCCURRENCES


def swapped(shown: str, index: int, letter: str) -> str:
    """``shown`` with the letter at ``index`` replaced by ``letter`` (upper case)."""
    shown = shown.upper()
    return shown[:index] + letter.upper() + shown[index + 1 :]


def common_fixes(shown: str, letter: str) -> list[int]:
    """Positions of ``shown`` where putting ``letter`` instead makes a common word."""
    return [
        i
        for i in range(len(shown))
        if shown[i].upper() != letter.upper() and is_common_word(swapped(shown, i, letter))
    ]
