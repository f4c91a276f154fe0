"""Keypoint names ``<object>_<part>_<location>``: the object's label and the part words.

:func:`split_keypoint` finds the object words of a name against the visible labels (the rule
of :mod:`common.lib.perception.labels`, longest prefix first); :func:`parse_part` reads the
remaining words as a :class:`PartQuery`: one part, an optional location, and sides. Word
order is free ("left_end" = "end_left"); synonyms map onto the canonical words below; an
unknown word is an error that lists the vocabulary. The Vision Module grounds these parts;
the heuristic agents read them to tell where a keypoint will lie.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Literal

from common.contracts.errors import GroundingError
from common.lib.perception.labels import candidate_labels
from common.lib.perception.words import IGNORED_LABELS, singular, words_of

Part = Literal[
    "body", "top", "bottom", "surface", "rim", "inside", "lip", "handle", "end", "face", "tool"
]
SideWord = Literal["left", "right", "front", "back"]

PART_WORDS: dict[str, Part] = {
    "body": "body",
    "object": "body",
    "whole": "body",
    "top": "top",
    "upper": "top",
    "bottom": "bottom",
    "lower": "bottom",
    "underside": "bottom",
    "surface": "surface",
    "rim": "rim",
    "opening": "rim",
    "mouth": "rim",
    "inside": "inside",
    "interior": "inside",
    "inner": "inside",
    "floor": "inside",
    "lip": "lip",
    "handle": "handle",
    "grip": "handle",
    "end": "end",
}
"""Word → part. ``center`` alone (or with ``middle``) means the body."""

PART_MEANINGS: dict[Part, str] = {
    "body": "the centre of the object's bulk",
    "top": "its top surface (the highest region seen from above)",
    "bottom": "its underside, where it rests",
    "surface": "the middle of its visible surface (a flat mark, a board, a cloth)",
    "rim": "the centre of a container's opening, at rim height",
    "inside": "a container's inside floor",
    "lip": "the open edge of a flat container such as a dustpan",
    "handle": "the middle of its handle",
    "end": "one end of a long object: name exactly one side, e.g. `tie_left_end`",
}
"""What each part names on an object (the prompts render this table with :data:`PART_WORDS`)."""

TOOL_WORDS = frozenset(
    {"sole", "edge", "blade", "tip", "bristle", "felt", "working", "head", "pad"}
)
TOOL_EXAMPLES = ("iron_sole_center", "knife_edge_center", "brush_bristles_bottom")
"""Keypoints naming the working end of a held tool, as the prompts show them."""
"""The working end of a tool held in the gripper (the far end along the approach axis).
``face`` alone also names it; with a side (``front_face``) it names that vertical face."""

SIDE_WORDS: dict[str, SideWord] = {
    "left": "left",
    "right": "right",
    "front": "front",
    "near": "front",
    "back": "back",
    "rear": "back",
    "far": "back",
}
CENTER_WORDS = frozenset({"center", "centre", "middle", "mid", "centroid"})
FILLER_WORDS = frozenset({"side", "part", "point", "area", "region", "of", "the", "most"})


@dataclass(frozen=True)
class PartQuery:
    """What the part words ask for: a part, the sides it is moved to, whether it is a tool's
    working end; ``words`` are the original words (for messages)."""

    part: Part
    sides: tuple[SideWord, ...] = ()
    words: tuple[str, ...] = ()

    @property
    def text(self) -> str:
        return "_".join(self.words)


def all_words() -> list[str]:
    """Every word the vocabulary knows (for error messages and label splitting)."""
    return sorted(set(PART_WORDS) | TOOL_WORDS | set(SIDE_WORDS) | CENTER_WORDS | FILLER_WORDS)


def _split(words: tuple[str, ...]) -> list[str]:
    out: list[str] = []
    for word in words:
        out.extend(w for w in word.lower().split("-") if w)
    return [singular(w) if w not in SIDE_WORDS else w for w in out]


def parse_part(words: tuple[str, ...], *, keypoint: str) -> PartQuery:
    """Parse the part/location words of ``keypoint``; unknown words raise GroundingError."""
    parts: list[Part] = []
    sides: list[SideWord] = []
    split = _split(words)
    for word in split:
        if word in FILLER_WORDS or word in CENTER_WORDS or word == "face":
            continue
        if word in TOOL_WORDS:
            parts.append("tool")
        elif word in PART_WORDS:
            parts.append(PART_WORDS[word])
        elif word in SIDE_WORDS:
            sides.append(SIDE_WORDS[word])
        else:
            raise GroundingError(
                f"keypoint {keypoint!r}: unknown part or location {word!r}; known: "
                + ", ".join(all_words()),
                hint="see services/grounding/README.md, 'Vision Module vocabulary'",
            )
    if "face" in split and not parts and not sides:
        parts.append("tool")  # "eraser_face": a tool's working face
    if "tool" in parts:
        # "bristles_bottom", "sole_center": a tool part with a location word
        return PartQuery("tool", tuple(sides), words)
    distinct = list(dict.fromkeys(parts))
    if len(distinct) > 1 and set(distinct) == {"inside", "bottom"}:
        distinct = ["inside"]  # "inside_bottom": the floor of a container
    if len(distinct) > 1:
        raise GroundingError(
            f"keypoint {keypoint!r} names several parts ({', '.join(distinct)}); name one, "
            "e.g. rim_center or top_front"
        )
    _check_sides(sides, keypoint)
    if not distinct:
        return PartQuery("face" if sides else "body", tuple(sides), words)
    if distinct[0] == "end" and len(sides) != 1:
        raise GroundingError(
            f"keypoint {keypoint!r}: which end? name one side, e.g. left_end or right_end"
        )
    return PartQuery(distinct[0], tuple(sides), words)


def _check_sides(sides: list[SideWord], keypoint: str) -> None:
    opposite = {("left", "right"), ("front", "back")}
    for a, b in opposite:
        if a in sides and b in sides:
            raise GroundingError(f"keypoint {keypoint!r} names opposite sides {a} and {b}")
    if len(set(sides)) != len(sides):
        raise GroundingError(f"keypoint {keypoint!r} repeats a side")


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
    vocabulary = {singular(w) for w in part_words}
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
