"""Which visible object a phrase or a keypoint name means: synonyms, colours, plurals.

Segment labels are what a detector says ("white bowl", "letter block A", "trash 2"). People
and agents name objects more loosely: "the mug" for the cup, "bowl" for the white bowl, "the
red scribble", "fruits". :func:`resolve_label` maps a phrase to exactly one label, or raises
:class:`~common.contracts.errors.GroundingError`
listing the visible labels (or the ones it could not
choose between). :func:`split_keypoint` finds the object part of a keypoint name
``<object>_<part>_<location>`` against the visible labels.

Matching, on normalised words (lower case, articles dropped, plurals made singular, synonyms
replaced), first rule that gives one label wins:

1. the words equal a label's words (or their concatenation: "whiteboard" = "white board");
2. the words are a subset of exactly one label's words ("bowl" → "white bowl");
3. the words without colour words equal a label's words ("red cup" → "cup").

Several labels matching one rule is an ambiguity error naming them.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from common.contracts.errors import GroundingError

SYNONYMS: dict[str, str] = {
    "mug": "cup",
    "beaker": "cup",
    "tumbler": "cup",
    "sphere": "ball",
    "receiver": "handset",
    "rubbish": "trash",
    "garbage": "trash",
    "litter": "trash",
    "pen": "marker",
    "bin": "basket",
    "centre": "center",
}
"""Word → the word labels use for it."""

_COLOUR_NAMES = (
    "red green blue yellow orange purple pink white black grey gray brown tan silver gold "
    "navy beige cream violet"
)
COLOURS = frozenset(_COLOUR_NAMES.split())
"""Colour words: dropped by rule 3 when a label does not mention the colour."""

_ARTICLES = frozenset({"the", "a", "an", "this", "that"})
_NOT_PLURAL = frozenset({"glass", "grass", "cross", "bus", "lens", "series", "is", "was"})
_IRREGULAR = {"knives": "knife", "leaves": "leaf", "mice": "mouse", "teeth": "tooth"}
IGNORED_LABELS = frozenset({"robot"})
"""Labels never meant by a phrase unless named exactly (the arm itself)."""


def singular(word: str) -> str:
    """A plural noun made singular by the common English rules ("fruits" → "fruit")."""
    if word in _IRREGULAR:
        return _IRREGULAR[word]
    if len(word) <= 3 or word in _NOT_PLURAL or word.endswith("ss"):
        return word
    if word.endswith("ies") and len(word) > 4:
        return word[:-3] + "y"
    if word.endswith(("ches", "shes", "xes", "sses", "zes")):
        return word[:-2]
    if word.endswith("s") and not word.endswith(("us", "is")):
        return word[:-1]
    return word


def normalise_word(word: str) -> str:
    """Lower case, singular, synonym-replaced."""
    w = singular(word.lower())
    return SYNONYMS.get(w, w)


def words_of(text: str) -> tuple[str, ...]:
    """Normalised words of a phrase or label; underscores and dashes separate words."""
    raw = [w for w in re.split(r"[^a-z0-9]+", text.lower()) if w and w not in _ARTICLES]
    return tuple(normalise_word(w) for w in raw)


def _matches(query: tuple[str, ...], labels: Iterable[str]) -> list[str]:
    table = {label: words_of(label) for label in labels}
    joined = "".join(query)
    for rule in (
        lambda w: w == query or "".join(w) == joined,
        lambda w: set(query) <= set(w),
        lambda w: tuple(q for q in query if q not in COLOURS) == w,
    ):
        found = sorted(label for label, w in table.items() if rule(w))
        if found:
            return found
    return []


def candidate_labels(phrase: str, labels: Iterable[str]) -> list[str]:
    """Every visible label the phrase could mean under the first rule that matches any."""
    query = words_of(phrase)
    if not query:
        return []
    labels = list(labels)
    exact = [label for label in labels if words_of(label) == query]
    if exact:
        return sorted(exact)
    return _matches(query, [label for label in labels if label not in IGNORED_LABELS])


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


@dataclass(frozen=True)
class KeypointName:
    """A keypoint name split into the object it lies on and the words naming the part."""

    name: str
    label: str
    object_words: tuple[str, ...]
    part_words: tuple[str, ...]


def split_keypoint(
    name: str, labels: Iterable[str], part_words: Sequence[str] = ()
) -> KeypointName:
    """Split ``<object>_<part>_<location>`` at the longest object prefix naming a label.

    Prefixes are tried longest first, exact label matches before looser ones, and a prefix
    always leaves at least one word for the part. ``part_words`` (the part/location
    vocabulary) are never taken as object words by the loose rules. Unknown objects raise a
    GroundingError listing the visible labels.
    """
    tokens = tuple(t for t in name.lower().split("_") if t)
    labels = sorted(set(labels))
    vocabulary = {normalise_word(w) for w in part_words}
    if len(tokens) < 2:
        raise GroundingError(
            f"keypoint {name!r} must be <object>_<part>_<location>, e.g. ball_body_center"
        )
    ambiguous: list[str] = []
    for exact_only in (True, False):
        for cut in range(len(tokens) - 1, 0, -1):
            prefix = tokens[:cut]
            phrase = " ".join(prefix)
            if not exact_only and vocabulary & set(words_of(phrase)):
                continue
            query = words_of(phrase)
            if exact_only:
                found = [lb for lb in labels if words_of(lb) == query]
            else:
                found = candidate_labels(phrase, labels)
            if len(found) == 1:
                return KeypointName(name, found[0], prefix, tokens[cut:])
            if len(found) > 1 and not ambiguous:
                ambiguous = found
    if ambiguous:
        raise GroundingError(
            f"keypoint {name!r}: the object could be any of {', '.join(ambiguous)}",
            hint="name the object more precisely (e.g. with its colour)",
        )
    shown = [lb for lb in labels if lb not in IGNORED_LABELS]
    raise GroundingError(
        f"keypoint {name!r}: unknown object {' '.join(tokens[:-1])!r} (or a prefix of it); "
        f"visible: {', '.join(shown) or 'nothing'}",
        hint="name one of the visible objects, words joined by '_' (e.g. white_bowl_rim_center)",
    )
