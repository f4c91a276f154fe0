"""Reading instructions: normalisation and phrases in a token sequence.

``normalise`` lowers the case, drops politeness ("could you please …"), articles, possessive
``'s`` and punctuation except clause separators (``,`` ``;`` ``:``), splits hyphenated words
("counter-clockwise" → "counter clockwise") and turns plurals into singulars. The result is a
tuple of tokens. Which visible objects the tokens name is the perception library's one rule
(:func:`common.lib.perception.labels.find_mentions`), the one the Vision Module uses too.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from common.lib.perception.words import normalise_tokens
from services.agents.heuristic.vocabulary import FILLER_PHRASES

SEPARATORS = frozenset({",", ";", ":"})
"""Tokens kept from punctuation: they separate clauses."""

_FILLERS = tuple(sorted((tuple(p.split()) for p in FILLER_PHRASES), key=len, reverse=True))


def _strip_fillers(tokens: list[str]) -> list[str]:
    out: list[str] = []
    i = 0
    while i < len(tokens):
        for phrase in _FILLERS:
            if tuple(tokens[i : i + len(phrase)]) == phrase:
                i += len(phrase)
                break
        else:
            out.append(tokens[i])
            i += 1
    return out


def normalise(text: str) -> tuple[str, ...]:
    """The instruction as normalised tokens (see the module docstring)."""
    text = text.lower().replace("’", "'").replace("`", "'")
    text = re.sub(r"'s\b", " ", text)
    text = re.sub(r"n't\b", " not", text)
    text = re.sub(r"[-_/]", " ", text)
    text = re.sub(r"([,;:])", r" \1 ", text)
    text = re.sub(r"[^a-z0-9,;: ']", " ", text)
    tokens = [t.strip("'") for t in text.split()]
    return normalise_tokens(_strip_fillers([t for t in tokens if t]))


def contains(tokens: Sequence[str], phrase: str | Sequence[str]) -> bool:
    """True if the word sequence ``phrase`` occurs contiguously in ``tokens``."""
    words = tuple(phrase.split()) if isinstance(phrase, str) else tuple(phrase)
    n = len(words)
    return any(tuple(tokens[i : i + n]) == words for i in range(len(tokens) - n + 1))
