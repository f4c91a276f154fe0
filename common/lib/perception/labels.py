"""Which visible object a phrase means: one rule for the agents and the Vision Module.

Segment labels are what a detector says ("white bowl", "letter block A", "trash 2"); people
and agents name objects more loosely: "the mug" for the cup, "bowl" for the white bowl, "the
red scribble", "the fruits". A label is named by these word sequences (its *forms*, best
first; words normalised by :mod:`common.lib.perception.words`):

=====================================  ===============================  =====
form                                   example                          score
=====================================  ===============================  =====
all its words (or them run together)   "white bowl", "white board"      10 + n
its noun with its identifier           "block T", "T block", "trash 2"  9
its words without colours              "letter block" (of "… A")        8
its noun alone                         "bowl", "can", "nut"             5
a synonym of it or of its noun         "mug" → cup, "bin" → basket      4
its category                           "fruit" → apple                  3
=====================================  ===============================  =====

A colour said before a form (up to three words before it) must be one of the label's colours
when the label has any ("red scribble" is not the blue scribble; "red cup" may be the cup)
and adds 1 when it is. A modifier alone ("white", "soda", "phone") names nothing: it only
chooses among objects of one kind. The robot is named only by its own word.

:func:`find_mentions` finds the labels named in a sentence (the heuristic agents read
instructions with it); :func:`candidate_labels` / :func:`resolve_label` take a whole phrase
(a keypoint's object words, "use the other <phrase>") and keep the best-scoring labels —
several is an ambiguity error naming them, none an error listing the visible labels.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from functools import cache

from common.contracts.errors import GroundingError
from common.lib.perception.words import (
    CATEGORIES,
    COLOURS,
    IGNORED_LABELS,
    SYNONYMS,
    colours_of,
    descriptive_words,
    head_noun,
    in_category,
    words_of,
)

MODIFIER_WINDOW = 3
"""Words before a form that may modify it ("the small red ball")."""

Form = tuple[tuple[str, ...], float]


@cache
def label_forms(label: str) -> tuple[Form, ...]:
    """The word sequences that name ``label``, each with its score (see the module table)."""
    words = words_of(label)
    forms: list[Form] = [(words, 10.0 + len(words))]
    if label in IGNORED_LABELS:
        return tuple(forms)
    descriptive = descriptive_words(label)
    head = head_noun(label)
    synonyms = list(SYNONYMS.get(" ".join(label.lower().split()), ()))
    if head is not None:
        if len(words) > 1:
            forms.append(((head,), 5.0))
        synonyms += SYNONYMS.get(head, ())
        if len(descriptive) > 1:
            forms.append((descriptive, 8.0))
            synonyms += SYNONYMS.get(" ".join(descriptive), ())
        identifier = [w for w in words if len(w) == 1 or w.isdigit()]
        if identifier:
            forms += [((head, *identifier), 9.0), ((*identifier, head), 9.0)]
    forms += [(words_of(synonym), 4.0) for synonym in dict.fromkeys(synonyms)]
    forms += [((category,), 3.0) for category in CATEGORIES if in_category(label, category)]
    return tuple(forms)


@dataclass(frozen=True)
class Mention:
    """A visible object named in a token sequence, at ``tokens[start:end]``."""

    label: str
    start: int
    end: int
    score: float


def _spans(tokens: Sequence[str], form: tuple[str, ...]) -> Iterator[tuple[int, int]]:
    """(start, end) of every run of ``tokens`` that spells ``form`` ("white board" spells
    "whiteboard" and the other way round)."""
    target = "".join(form)
    for start in range(len(tokens)):
        text = ""
        for end in range(start, len(tokens)):
            text += tokens[end]
            if text == target:
                yield start, end + 1
            if not target.startswith(text):
                break


def _colour_fit(tokens: Sequence[str], start: int, label: str) -> float | None:
    """None when a colour said just before ``start`` contradicts the label's colours; 1 when
    it is one of them, else 0."""
    said = {w for w in tokens[max(0, start - MODIFIER_WINDOW) : start] if w in COLOURS}
    colours = colours_of(label)
    if said and colours and not said & colours:
        return None
    return 1.0 if said & colours else 0.0


def _candidates(tokens: Sequence[str], labels: Iterable[str]) -> list[Mention]:
    """Every (label, span) a form names, with its score."""
    found = []
    for label in labels:
        for form, score in label_forms(label):
            for start, end in _spans(tokens, form):
                fit = _colour_fit(tokens, start, label)
                if fit is None:
                    continue
                bonus = fit if score < 10 else 0.0
                found.append(Mention(label, start, end, score + bonus))
    return found


def find_mentions(
    tokens: Sequence[str], labels: Iterable[str], *, exclude: Iterable[str] = ()
) -> list[Mention]:
    """Non-overlapping mentions of visible objects in normalised ``tokens``, in order.

    The best-scoring mentions are taken first. Where several labels fit the same words
    equally well ("phone" fits "handset" and "phone base"), each is returned with the same
    span; callers pick by role. ``exclude`` drops labels (e.g. "table", "robot").
    """
    skip = set(exclude)
    candidates = _candidates(tokens, [label for label in labels if label not in skip])
    candidates.sort(key=lambda m: (-m.score, m.start, m.label))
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


def _whole_phrase(phrase: str, labels: Iterable[str]) -> list[Mention]:
    """Mentions that take the whole phrase: a form at its end, only colours before it."""
    tokens = words_of(phrase)
    return [
        m
        for m in _candidates(tokens, labels)
        if m.end == len(tokens) and all(t in COLOURS for t in tokens[: m.start])
    ]


def candidate_labels(phrase: str, labels: Iterable[str]) -> list[str]:
    """The visible labels ``phrase`` names best (several when it is ambiguous), sorted."""
    found = _whole_phrase(phrase, labels)
    if not found:
        return []
    best = max(m.score for m in found)
    return sorted({m.label for m in found if m.score == best})


def naming_labels(phrase: str, labels: Iterable[str]) -> list[str]:
    """Every visible label ``phrase`` can name by any of its forms ("bolt": "bolt" and
    "other bolt"), best first."""
    found = sorted(_whole_phrase(phrase, labels), key=lambda m: (-m.score, m.label))
    return list(dict.fromkeys(m.label for m in found))


def resolve_label(phrase: str, labels: Iterable[str]) -> str:
    """The one visible label ``phrase`` means; errors list the visible or competing labels."""
    labels = sorted(set(labels))
    found = candidate_labels(phrase, labels)
    if len(found) == 1:
        return found[0]
    if not found:
        raise GroundingError(
            f"unknown object {phrase!r}; visible: {', '.join(labels) or 'nothing'}",
            hint="name one of the visible objects",
        )
    raise GroundingError(
        f"{phrase!r} could be any of: {', '.join(found)}",
        hint="name the object more precisely (e.g. with its colour)",
    )


def other_label(phrase: str, used: Iterable[str], labels: Iterable[str]) -> tuple[str, str]:
    """(label in use, label to use instead) for "use the other <phrase>" / "use <phrase>".

    ``phrase`` names the kind ("nut": of a black nut in use and a silver nut, the silver
    one) or the object to use ("silver nut": it replaces the object in use of its kind, the
    one with the same noun). Errors say what is in use and what is visible.
    """
    labels = sorted(set(labels) - IGNORED_LABELS - {"table"})
    used = sorted(set(used))
    named = naming_labels(phrase, labels)
    in_use = [label for label in named if label in used]
    others = [label for label in named if label not in used]
    if not in_use and others:
        new = others[0]
        same_kind = [label for label in used if head_noun(label) == head_noun(new)]
        in_use, others = same_kind[:1], [new]
    if not in_use:
        raise GroundingError(
            f"no object in use is a {phrase!r}; in use: {', '.join(used) or 'none'}",
            hint="name an object the output uses",
        )
    if len(others) != 1:
        raise GroundingError(
            f"which {phrase!r}? candidates: {', '.join(others)}"
            if others
            else f"no other visible object of the same kind as the {in_use[0]}; visible: "
            f"{', '.join(labels)}",
            hint="name the object to use by its label",
        )
    return in_use[0], others[0]
