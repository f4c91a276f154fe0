"""Label resolution: synonyms, colours, plurals, ambiguity, keypoint-name splitting."""

from __future__ import annotations

import pytest

from common.contracts.errors import GroundingError
from common.lib.perception.labels import (
    candidate_labels,
    resolve_label,
    singular,
    split_keypoint,
    words_of,
)

SEPARATE = ["table", "robot", "white bowl", "pink container", "apple", "soda can", "banana"]
NUTS = ["table", "robot", "bolt", "black nut", "other bolt", "silver nut"]
PARTS = ["body", "center", "top", "rim", "handle", "left", "end", "surface", "front"]


@pytest.mark.parametrize(
    ("word", "expected"),
    [
        ("fruits", "fruit"),
        ("boxes", "box"),
        ("berries", "berry"),
        ("ties", "tie"),
        ("glasses", "glass"),
        ("knives", "knife"),
        ("bus", "bus"),
        ("ball", "ball"),
    ],
)
def test_singular(word, expected):
    assert singular(word) == expected


@pytest.mark.parametrize(
    ("phrase", "labels", "expected"),
    [
        ("the mug", ["cup", "box", "table"], "cup"),
        ("white bowl", SEPARATE, "white bowl"),
        ("bowl", SEPARATE, "white bowl"),
        ("the red scribble", ["whiteboard", "red scribble", "blue scribble"], "red scribble"),
        ("red cup", ["cup", "box"], "cup"),
        ("beads", ["cup", "beads", "box"], "beads"),
        ("bead", ["cup", "beads", "box"], "beads"),
        ("white board", ["whiteboard", "red scribble"], "whiteboard"),
        ("can", SEPARATE, "soda can"),
        ("Letter block A", ["letter block A", "letter block B"], "letter block A"),
        ("robot", ["robot", "ball"], "robot"),
    ],
)
def test_resolve_label(phrase, labels, expected):
    assert resolve_label(phrase, labels) == expected


def test_unknown_object_lists_the_visible_labels():
    with pytest.raises(GroundingError) as info:
        resolve_label("mug", ["ball", "basket", "table"])
    assert "unknown object 'mug'" in str(info.value)
    assert "visible: ball, basket, table" in str(info.value)


def test_ambiguous_phrase_names_the_candidates():
    with pytest.raises(GroundingError, match="could be any of: black nut, silver nut"):
        resolve_label("nut", NUTS)
    assert candidate_labels("scribble", ["red scribble", "blue scribble"]) == [
        "blue scribble",
        "red scribble",
    ]
    assert words_of("the Red_Scribbles") == ("red", "scribble")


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
