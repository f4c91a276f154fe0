"""Reading instructions: normalisation, and object mentions resolved against visible labels.

``normalise`` lowers the case, drops politeness ("could you please …"), articles, possessive
``'s`` and punctuation except clause separators (``,`` ``;`` ``:``), splits hyphenated words
("counter-clockwise" → "counter clockwise") and turns plurals into singulars. The result is a
tuple of tokens.

``find_mentions`` finds, in a token sequence, the visible objects it names: by the words of
their segmentation labels ("white bowl"), by the label's head word ("bowl"), or by a synonym
of the label or its head (:data:`.vocabulary.SYNONYMS`: "mug" → "cup", "board" →
"whiteboard"). A colour word in front of a mention must agree with the label's colour when
the label has one ("red scribble" is not "blue scribble").
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from services.agents.heuristic.vocabulary import (
    ARTICLES,
    COLOURS,
    FILLER_PHRASES,
    IRREGULAR_PLURALS,
    NOT_PLURAL,
    SYNONYMS,
)

SEPARATORS = frozenset({",", ";", ":"})
"""Tokens kept from punctuation: they separate clauses."""

_FILLERS = tuple(sorted((tuple(p.split()) for p in FILLER_PHRASES), key=len, reverse=True))
_IDENTIFIED = frozenset({"block", "letter", "tile", "key"})
"""After these words a single letter is an identifier ("block A"), not an article."""
_MODIFIER_WINDOW = 3
"""Words before a head word that may modify it ("the small red ball")."""


def singular(word: str) -> str:
    """The singular of an English noun (good enough for object words)."""
    if word in IRREGULAR_PLURALS:
        return IRREGULAR_PLURALS[word]
    if word in NOT_PLURAL or len(word) <= 3 or not word.endswith("s") or word.endswith("ss"):
        return word
    if word.endswith("ies") and len(word) > 4:
        return word[:-3] + "y"
    if re.search(r"(ch|sh|x|z)es$", word):
        return word[:-2]
    return word[:-1]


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
    tokens = _strip_fillers([t for t in tokens if t])
    kept = [
        t
        for i, t in enumerate(tokens)
        if t not in ARTICLES or (i > 0 and tokens[i - 1] in _IDENTIFIED)
    ]
    return tuple(singular(t) for t in kept)


def words_of(label: str) -> tuple[str, ...]:
    """A label's normalised words: ``"letter block T"`` → ``("letter", "block", "t")``."""
    return tuple(singular(w) for w in re.split(r"[\s_]+", label.lower()) if w)


def slug(label: str) -> str:
    """A label as keypoint/subtask words: ``"soda can"`` → ``"soda_can"``."""
    return "_".join(re.split(r"[\s_]+", label.lower().strip()))


def contains(tokens: Sequence[str], phrase: str | Sequence[str]) -> bool:
    """True if the word sequence ``phrase`` occurs contiguously in ``tokens``."""
    words = tuple(phrase.split()) if isinstance(phrase, str) else tuple(phrase)
    n = len(words)
    return any(tuple(tokens[i : i + n]) == words for i in range(len(tokens) - n + 1))


def find(tokens: Sequence[str], phrase: str) -> int:
    """Index of the first occurrence of ``phrase`` in ``tokens``, or -1."""
    words = tuple(phrase.split())
    n = len(words)
    for i in range(len(tokens) - n + 1):
        if tuple(tokens[i : i + n]) == words:
            return i
    return -1


@dataclass(frozen=True)
class Mention:
    """A visible object named in a token sequence, at ``tokens[start:end]``."""

    label: str
    start: int
    end: int
    score: float


def _label_forms(label: str) -> list[tuple[tuple[str, ...], float]]:
    """Word sequences that name ``label``, with a score (full label best)."""
    words = words_of(label)
    forms: list[tuple[tuple[str, ...], float]] = [(words, 10.0 + len(words))]
    key = " ".join(w for w in label.lower().split())
    extra = list(SYNONYMS.get(key, ()))
    descriptive = [w for w in words if w not in COLOURS and len(w) > 1]
    if descriptive:
        head = descriptive[-1]
        if len(words) > 1:
            forms.append(((head,), 5.0))
        extra += list(SYNONYMS.get(head, ()))
        if len(descriptive) > 1:
            forms.append((tuple(descriptive), 8.0))
            extra += list(SYNONYMS.get(" ".join(descriptive), ()))
    for synonym in extra:
        forms.append((tuple(singular(w) for w in synonym.split()), 4.0))
    identifier = [w for w in words if len(w) == 1 or w.isdigit()]
    if identifier and descriptive:
        # "block T", "T block", "trash 2"
        forms.append(((descriptive[-1], *identifier), 9.0))
        forms.append(((*identifier, descriptive[-1]), 9.0))
    return forms


def _colour_conflict(tokens: Sequence[str], start: int, label: str) -> bool:
    label_colours = {w for w in words_of(label) if w in COLOURS}
    if not label_colours:
        return False
    window = tokens[max(0, start - _MODIFIER_WINDOW) : start]
    said = {w for w in window if w in COLOURS}
    return bool(said) and not (said & label_colours)


def _colour_bonus(tokens: Sequence[str], start: int, label: str) -> float:
    label_colours = {w for w in words_of(label) if w in COLOURS}
    window = tokens[max(0, start - _MODIFIER_WINDOW) : start]
    return 1.0 if label_colours & set(window) else 0.0


def _candidates(tokens: Sequence[str], labels: Iterable[str]) -> list[Mention]:
    found = []
    for label in labels:
        for form, score in _label_forms(label):
            n = len(form)
            for i in range(len(tokens) - n + 1):
                if tuple(tokens[i : i + n]) != form or _colour_conflict(tokens, i, label):
                    continue
                bonus = _colour_bonus(tokens, i, label) if score < 10 else 0.0
                found.append(Mention(label, i, i + n, score + bonus))
    return found


def find_mentions(
    tokens: Sequence[str], labels: Iterable[str], *, exclude: Iterable[str] = ()
) -> list[Mention]:
    """Non-overlapping mentions of visible objects in ``tokens``, in order of appearance.

    Where several labels fit the same words ("phone" fits "handset" and "phone base"), each
    is returned with the same span; callers pick by role. ``exclude`` drops labels (e.g.
    "table", "robot").
    """
    skip = set(exclude)
    candidates = _candidates(tokens, [label for label in labels if label not in skip])
    candidates.sort(key=lambda m: (-m.score, m.start))
    taken: list[Mention] = []
    for mention in candidates:
        overlapping = [t for t in taken if t.start < mention.end and mention.start < t.end]
        if not overlapping or all(
            (t.start, t.end, t.score) == (mention.start, mention.end, mention.score)
            and t.label != mention.label
            for t in overlapping
        ):
            taken.append(mention)
    return sorted(taken, key=lambda m: (m.start, -m.score, m.label))


def mentioned_labels(
    tokens: Sequence[str], labels: Iterable[str], *, exclude: Iterable[str] = ()
) -> list[str]:
    """The labels mentioned in ``tokens``, in order of first appearance, unique."""
    return list(dict.fromkeys(m.label for m in find_mentions(tokens, labels, exclude=exclude)))
