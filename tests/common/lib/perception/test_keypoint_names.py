"""Keypoint names: the object prefix against the labels, then the part/location words."""

from __future__ import annotations

import pytest

from common.contracts.errors import GroundingError
from common.lib.perception.keypoint_names import parse_part, split_keypoint

SEPARATE = ["table", "robot", "white bowl", "pink container", "apple", "soda can", "banana"]
NUTS = ["table", "robot", "bolt", "black nut", "other bolt", "silver nut"]
PARTS = ["body", "center", "top", "rim", "handle", "left", "end", "surface", "front"]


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


@pytest.mark.parametrize(
    ("name", "label", "part"),
    [
        ("bolt_top_center", "bolt", ("top", "center")),
        ("other_bolt_top_center", "other bolt", ("top", "center")),
        ("black_nut_top_center", "black nut", ("top", "center")),
        ("white_bowl_rim_center", "white bowl", ("rim", "center")),
        ("soda_can_body_center", "soda can", ("body", "center")),
        ("bowl_rim_center", "white bowl", ("rim", "center")),
        ("red_apple_body_center", "apple", ("body", "center")),
        ("letter_block_a_top_center", "letter block A", ("top", "center")),
        ("trash_2_body_center", "trash 2", ("body", "center")),
    ],
)
def test_split_keypoint(name, label, part):
    labels = SEPARATE + NUTS + ["letter block A", "letter block B", "trash 1", "trash 2"]
    found = split_keypoint(name, labels, PARTS)
    assert (found.label, found.part_words) == (label, part)


def test_split_keypoint_errors():
    with pytest.raises(GroundingError) as info:
        split_keypoint("mug_handle_center", SEPARATE, PARTS)
    message = str(info.value)
    assert "unknown object" in message and "apple, banana, pink container" in message
    assert "robot" not in message.split("visible:")[1]
    with pytest.raises(GroundingError, match="black nut, silver nut"):
        split_keypoint("nut_top_center", NUTS, PARTS)
    with pytest.raises(GroundingError, match="<object>_<part>_<location>"):
        split_keypoint("ball", ["ball"], PARTS)
