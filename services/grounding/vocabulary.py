"""The part/location words of keypoint names and how they combine (see README.md).

A keypoint name is ``<object>_<part>_<location>``; once the object words are matched to a
visible label (:func:`common.lib.perception.labels.split_keypoint`), the remaining words are
parsed here into a :class:`PartQuery`: one part, an optional location, and sides. Word order
is free ("left_end" = "end_left"); synonyms map onto the canonical words below; an unknown
word is an error that lists the vocabulary.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from common.contracts.errors import GroundingError
from common.lib.perception.labels import singular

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

TOOL_WORDS = frozenset(
    {"sole", "edge", "blade", "tip", "bristle", "felt", "working", "head", "pad"}
)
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
