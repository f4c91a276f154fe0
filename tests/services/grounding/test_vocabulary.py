"""Part/location words: parsing, synonyms, combinations and the errors for bad names."""

from __future__ import annotations

import pytest

from common.contracts.errors import GroundingError
from services.grounding.vocabulary import parse_part


@pytest.mark.parametrize(
    ("words", "part", "sides"),
    [
        (("body", "center"), "body", ()),
        (("center",), "body", ()),
        (("middle", "center"), "body", ()),
        (("top", "center"), "top", ()),
        (("rim", "center"), "rim", ()),
        (("inside", "bottom"), "inside", ()),
        (("inside", "center"), "inside", ()),
        (("left", "end"), "end", ("left",)),
        (("end", "right"), "end", ("right",)),
        (("front", "center"), "face", ("front",)),
        (("front", "face"), "face", ("front",)),
        (("face",), "tool", ()),
        (("bristles", "bottom"), "tool", ()),
        (("sole", "center"), "tool", ()),
        (("surface", "front-left"), "surface", ("front", "left")),
        (("top", "back"), "top", ("back",)),
        (("handle", "center"), "handle", ()),
        (("lip", "center"), "lip", ()),
    ],
)
def test_parse_part(words, part, sides):
    query = parse_part(words, keypoint="x_" + "_".join(words))
    assert (query.part, query.sides) == (part, sides)


@pytest.mark.parametrize(
    ("words", "message"),
    [
        (("spout", "center"), "unknown part or location 'spout'"),
        (("rim", "handle"), "names several parts"),
        (("end",), "which end?"),
        (("left", "right", "end"), "opposite sides"),
    ],
)
def test_bad_part_words(words, message):
    with pytest.raises(GroundingError, match=message) as info:
        parse_part(words, keypoint="cup_" + "_".join(words))
    assert "cup_" in str(info.value)


def test_unknown_word_lists_the_vocabulary():
    with pytest.raises(GroundingError) as info:
        parse_part(("spout",), keypoint="cup_spout")
    text = str(info.value)
    for word in ("rim", "handle", "inside", "lip", "left", "front", "sole", "edge"):
        assert word in text
