"""The one phrase → label rule: forms, synonyms, colours, plurals, categories, ambiguity,
mentions in a sentence and "use the other …"."""

from __future__ import annotations

import pytest

from common.contracts.errors import GroundingError
from common.lib.perception.labels import (
    candidate_labels,
    find_mentions,
    mentioned_labels,
    naming_labels,
    other_label,
    resolve_label,
)
from common.lib.perception.words import head_noun, in_category, singular, words_of

SEPARATE = ["table", "robot", "white bowl", "pink container", "apple", "soda can", "banana"]
NUTS = ["table", "robot", "bolt", "black nut", "other bolt", "silver nut"]


PLURALS = {
    "fruits": "fruit",
    "boxes": "box",
    "berries": "berry",
    "ties": "tie",
    "glasses": "glass",
    "knives": "knife",
    "bus": "bus",
    "ball": "ball",
    "pieces": "piece",
    "does": "does",
    "contents": "contents",
}


def test_singular():
    assert {word: singular(word) for word in PLURALS} == PLURALS


def test_words_keep_identifier_letters_and_drop_articles():
    assert words_of("the Red_Scribbles") == ("red", "scribble")
    assert words_of("letter block A") == ("letter", "block", "a")
    assert words_of("a letter block") == ("letter", "block")
    assert head_noun("soda can") == "can" and head_noun("letter block T") == "block"
    assert in_category("apple", "fruit") and not in_category("soda can", "fruit")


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
        ("block T", ["letter block T", "letter block A"], "letter block T"),
        ("T block", ["letter block T", "letter block A"], "letter block T"),
        ("bolt", NUTS, "bolt"),
        ("fruit", ["apple", "soda can", "white bowl"], "apple"),
        ("dust pan", ["dustpan", "brush", "trash 1"], "dustpan"),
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


@pytest.mark.parametrize(
    ("labels", "expected"),
    [
        (["ball", "basket", "table"], ["basket"]),
        (["cup", "box", "table"], ["box"]),
        (["white bowl", "pink container"], ["pink container"]),
        (["ball", "basket", "box"], ["basket", "box"]),
    ],
)
def test_bin_means_whichever_bin_like_object_is_in_view(labels, expected):
    """One word may name several detector categories (a bin is a basket, a box or a
    container): the visible objects decide, and several is an ambiguity."""
    assert candidate_labels("bin", labels) == expected


def test_a_modifier_alone_names_nothing():
    assert candidate_labels("white", SEPARATE) == []
    assert candidate_labels("phone", ["handset", "phone base"]) == ["handset", "phone base"]
    assert candidate_labels("red scribble", ["blue scribble", "whiteboard"]) == []
    with pytest.raises(GroundingError, match="could be any of: apple, banana"):
        resolve_label("fruit", SEPARATE)


def test_mentions_in_a_sentence():
    tokens = ("put", "fruit", "into", "white", "bowl", ",", "other", "into", "pink", "container")
    mentions = find_mentions(tokens, SEPARATE, exclude=("table", "robot"))
    assert [(m.label, m.start) for m in mentions] == [
        ("apple", 1),
        ("banana", 1),
        ("white bowl", 3),
        ("pink container", 8),
    ]
    assert mentioned_labels(("erase", "red", "mark"), ["red scribble", "blue scribble"]) == [
        "red scribble"
    ]
    assert mentioned_labels(("pick", "up", "phone", "call"), ["handset", "phone base"]) == [
        "handset",
        "phone base",
    ]


def test_the_other_object():
    assert naming_labels("bolt", NUTS) == ["bolt", "other bolt"]
    assert other_label("nut", {"black nut", "bolt"}, NUTS) == ("black nut", "silver nut")
    assert other_label("bolt", {"black nut", "bolt"}, NUTS) == ("bolt", "other bolt")
    assert other_label("silver nut", {"black nut"}, NUTS) == ("black nut", "silver nut")
    with pytest.raises(GroundingError, match="no other visible object of the same kind as the"):
        other_label("ball", {"ball"}, ["ball", "basket", "table"])
    with pytest.raises(GroundingError, match="no object in use is a 'cup'"):
        other_label("cup", {"ball"}, ["ball", "cup"])
