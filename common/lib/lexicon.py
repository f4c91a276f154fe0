"""Common English words: the language shared by the letter-block scene and the heuristic agents.

The simulator uses it so that a misspelled row has exactly one fix (the row is not a word
itself, and only one letter can be replaced by the spare's to make one); the heuristic Task
Decomposer uses it to find that letter. Words are upper case; rank 0 is the most common.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

WORDS_FILE = Path(__file__).resolve().parent / "data" / "words.txt"


@cache
def word_ranks() -> dict[str, int]:
    """Word (upper case) → its rank in the word list (0 = most common)."""
    ranks: dict[str, int] = {}
    for line in WORDS_FILE.read_text(encoding="utf-8").splitlines():
        word = line.strip().upper()
        if word and not word.startswith("#") and word.isalpha():
            ranks.setdefault(word, len(ranks))
    return ranks


def is_word(text: str) -> bool:
    """True if ``text`` (any case) is in the word list."""
    return text.upper() in word_ranks()


def fixes(shown: str, letter: str) -> list[int]:
    """Positions of ``shown`` where putting ``letter`` instead makes a word."""
    shown, letter = shown.upper(), letter.upper()
    return [
        i
        for i in range(len(shown))
        if shown[i] != letter and is_word(shown[:i] + letter + shown[i + 1 :])
    ]
