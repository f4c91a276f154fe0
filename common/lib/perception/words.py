"""The words of object names: plurals, articles, colours, synonyms and categories.

Plain data and word-level rules, shared by everything that reads a name a person or an agent
gave an object (:mod:`common.lib.perception.labels` matches such names to segment labels).
Segment labels are what a detector says — a category noun, perhaps with modifiers ("white
bowl", "soda can", "letter block A", "trash 2") — so the noun decides what an object is and
the modifiers (colours, "soda", "phone") only choose among objects of one kind.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from types import MappingProxyType

ARTICLES: frozenset[str] = frozenset({"the", "a", "an", "some", "this", "that", "these", "those"})
IDENTIFIED: frozenset[str] = frozenset({"block", "letter", "tile", "key"})
"""After these words a single letter is an identifier ("block A"), not an article."""

IRREGULAR_PLURALS: MappingProxyType[str, str] = MappingProxyType(
    {
        "knives": "knife",
        "leaves": "leaf",
        "mice": "mouse",
        "teeth": "tooth",
        "pieces": "piece",
        "boxes": "box",
        "dishes": "dish",
        "glasses": "glass",
        "brushes": "brush",
        "peaches": "peach",
        "cherries": "cherry",
        "strawberries": "strawberry",
        "berries": "berry",
        "mangoes": "mango",
        "tomatoes": "tomato",
        "potatoes": "potato",
        "others": "other",
        "contents": "contents",
        "scissors": "scissors",
    }
)
"""Plural → singular where the regular rules are wrong."""

NOT_PLURAL: frozenset[str] = frozenset(
    [
        "glass",
        "grass",
        "cross",
        "press",
        "dress",
        "less",
        "unless",
        "across",
        "bus",
        "plus",
        "us",
        "thus",
        "gas",
        "lens",
        "series",
        "yes",
        "its",
        "this",
        "is",
        "was",
        "has",
        "does",
        "as",
        "always",
        "sometimes",
        "towards",
        "afterwards",
        "contents",
        "scissors",
        "clockwise",
    ]
)
"""Words that end in ``s`` but are not plurals."""

COLOURS: frozenset[str] = frozenset(
    [
        "red",
        "green",
        "blue",
        "yellow",
        "orange",
        "purple",
        "pink",
        "white",
        "black",
        "grey",
        "gray",
        "brown",
        "tan",
        "silver",
        "gold",
        "golden",
        "navy",
        "beige",
        "cream",
        "violet",
        "wood",
        "wooden",
    ]
)
"""Colour (and material) words: in a name they choose among objects of one kind."""

SYNONYMS: MappingProxyType[str, tuple[str, ...]] = MappingProxyType(
    {
        "basket": ("bin", "hamper"),
        "ball": ("sphere",),
        "cube": ("block", "box"),
        "drawer": ("tray",),
        "cabinet": ("cupboard", "chest", "dresser"),
        "handset": ("phone", "receiver", "telephone", "call"),
        "phone base": ("phone", "telephone", "cradle", "base"),
        "tie": ("necktie",),
        "iron": ("flatiron",),
        "bowl": ("dish",),
        "container": ("box", "bin", "tub", "tray"),
        "cup": ("mug", "glass", "beaker", "tumbler"),
        "box": ("bin", "container", "crate"),
        "wall": ("barrier", "obstacle", "divider", "fence", "partition"),
        "eraser": ("sponge", "wiper", "duster"),
        "whiteboard": ("board", "blackboard", "surface"),
        "scribble": ("mark", "marking", "drawing", "doodle", "writing", "line", "scrawl", "stain"),
        "microwave": ("oven",),
        "start button": ("button", "switch", "start"),
        "letter block": ("block", "letter", "tile", "cube"),
        "nut": ("hex nut", "nut"),
        "bolt": ("screw", "thread", "rod", "post"),
        "knife": ("blade", "cutter"),
        "dough": ("pastry", "bread", "clay"),
        "cutting board": ("board", "chopping board"),
        "brush": ("broom", "sweeper"),
        "dustpan": ("pan", "scoop"),
        "trash": ("rubbish", "garbage", "litter", "debris", "dirt", "waste", "junk", "crumb"),
        "beads": ("bead", "content", "contents", "marble", "pellet"),
        "soda can": ("can", "soda", "tin"),
        "toy block": ("block", "toy"),
        "rubber duck": ("duck",),
        "marker": ("pen",),
    }
)
"""A label's words (or its noun) → other words a person may use for that object. One word
may stand for several kinds ("bin": a basket, a box, a container); the visible objects
decide which it means."""

FRUITS: frozenset[str] = frozenset(
    [
        "apple",
        "orange",
        "lemon",
        "lime",
        "banana",
        "pear",
        "peach",
        "plum",
        "apricot",
        "cherry",
        "grape",
        "strawberry",
        "raspberry",
        "blueberry",
        "berry",
        "kiwi",
        "mango",
        "pineapple",
        "melon",
        "watermelon",
        "grapefruit",
        "mandarin",
        "tangerine",
        "fig",
        "papaya",
        "avocado",
        "coconut",
        "pomegranate",
        "fruit",
    ]
)
"""Words that name a fruit."""

CATEGORIES: MappingProxyType[str, frozenset[str]] = MappingProxyType({"fruit": FRUITS})
"""Category word → the label words that belong to it ("the fruits": every fruit in view)."""

IGNORED_LABELS: frozenset[str] = frozenset({"robot"})
"""Labels named only by their exact words (the arm itself)."""


def singular(word: str) -> str:
    """A plural noun made singular by the common English rules ("fruits" → "fruit")."""
    if word in IRREGULAR_PLURALS:
        return IRREGULAR_PLURALS[word]
    if word in NOT_PLURAL or len(word) <= 3 or not word.endswith("s") or word.endswith("ss"):
        return word
    if word.endswith(("us", "is")):
        return word
    if word.endswith("ies") and len(word) > 4:
        return word[:-3] + "y"
    if re.search(r"(ch|sh|ss|x|z)es$", word):
        return word[:-2]
    return word[:-1]


def normalise_tokens(tokens: Iterable[str]) -> tuple[str, ...]:
    """Lower-case tokens with articles dropped (not a letter after "block", "letter" …) and
    plurals made singular."""
    words = [t.lower() for t in tokens if t]
    kept = [
        w
        for i, w in enumerate(words)
        if w not in ARTICLES or (i > 0 and words[i - 1] in IDENTIFIED)
    ]
    return tuple(singular(w) for w in kept)


def words_of(text: str) -> tuple[str, ...]:
    """Normalised words of a phrase, a label or a keypoint's object part: anything but
    letters and digits separates words (``"the Red_Scribbles"`` → ``("red", "scribble")``)."""
    return normalise_tokens(re.split(r"[^a-z0-9]+", text.lower()))


def slug(label: str) -> str:
    """A label as keypoint/placeholder words: ``"soda can"`` → ``"soda_can"``."""
    return "_".join(re.split(r"[\s_]+", label.lower().strip()))


def colours_of(label: str) -> frozenset[str]:
    """The colour words of a label."""
    return frozenset(w for w in words_of(label) if w in COLOURS)


def descriptive_words(label: str) -> tuple[str, ...]:
    """A label's words that are neither colours nor single letters or digits (identifiers)."""
    return tuple(w for w in words_of(label) if w not in COLOURS and len(w) > 1 and not w.isdigit())


def head_noun(label: str) -> str | None:
    """The noun that says what the object is: the last descriptive word ("soda can" → "can",
    "letter block A" → "block"); None for a label of colours and identifiers only."""
    words = descriptive_words(label)
    return words[-1] if words else None


def in_category(label: str, category: str) -> bool:
    """True if ``label`` names a member of ``category`` (``in_category("apple", "fruit")``)."""
    return bool(set(words_of(label)) & CATEGORIES.get(category, frozenset()))
