"""Word lists of the heuristic agents: fillers, synonyms, irregular plurals, categories.

Plain data, read by :mod:`.language`; the README of this package documents what they mean.
"""

from __future__ import annotations

from types import MappingProxyType

FILLER_PHRASES: tuple[str, ...] = (
    "could you please",
    "could you",
    "can you please",
    "can you",
    "would you please",
    "would you kindly",
    "would you",
    "will you",
    "i would like you to",
    "i'd like you to",
    "i want you to",
    "i need you to",
    "please",
    "kindly",
    "go ahead and",
    "try to",
    "for me",
    "thank you",
    "thanks",
    "now",
)
"""Politeness and framing removed before the instruction is read (longest first)."""

ARTICLES: frozenset[str] = frozenset({"the", "a", "an", "some", "this", "that", "these", "those"})

IRREGULAR_PLURALS: MappingProxyType[str, str] = MappingProxyType(
    {
        "knives": "knife",
        "leaves": "leaf",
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
        "rubbish": "rubbish",
        "contents": "contents",
        "scissors": "scissors",
    }
)
"""Plural → singular where stripping the final ``s`` is wrong."""

NOT_PLURAL: frozenset[str] = frozenset(
    {
        "glass",
        "grass",
        "press",
        "bus",
        "gas",
        "its",
        "this",
        "is",
        "was",
        "has",
        "does",
        "across",
        "plus",
        "us",
        "yes",
        "lens",
        "dress",
        "less",
        "unless",
        "thus",
        "contents",
        "towards",
        "afterwards",
        "always",
        "sometimes",
        "scissors",
        "clockwise",
        "as",
    }
)
"""Words that end in ``s`` but are not plurals."""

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
        "cup": ("mug", "glass", "beaker"),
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
"""Label word(s) → other words a person may use for that object (matched per word)."""

FRUITS: frozenset[str] = frozenset(
    {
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
    }
)
"""Words that name a fruit (the ``sort`` family's category)."""

CATEGORIES: MappingProxyType[str, frozenset[str]] = MappingProxyType({"fruit": FRUITS})
"""Category word → the label words that belong to it."""

COMPLEMENT_WORDS: frozenset[str] = frozenset(
    {"other", "rest", "else", "remaining", "non", "nonfruit", "everything", "anything"}
)
"""Words that name "everything not in the category"."""

COLOURS: frozenset[str] = frozenset(
    {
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
        "silver",
        "gold",
        "golden",
        "navy",
        "tan",
        "wood",
        "wooden",
        "cream",
        "beige",
    }
)
"""Colour words: in a mention they select among objects of the same kind."""

TOOL_PARTS: MappingProxyType[str, str] = MappingProxyType(
    {
        "iron": "sole_center",
        "eraser": "bottom_center",
        "knife": "edge_center",
        "brush": "bristles_bottom",
    }
)
"""Tool label → the part/location of its working face (keypoint ``<tool>_<part>``)."""

DEFAULT_TOOL_PART = "bottom_center"
"""Working-face keypoint part of a tool not listed in :data:`TOOL_PARTS`."""
