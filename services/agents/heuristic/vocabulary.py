"""Word lists of the heuristic agents: politeness, complements, the working faces of tools.

Plain data; the words of object names (plurals, colours, synonyms, categories) are the
perception library's (:mod:`common.lib.perception.words`), shared with the Vision Module. The
README of this package documents what they mean.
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

COMPLEMENT_WORDS: frozenset[str] = frozenset(
    {"other", "rest", "else", "remaining", "non", "nonfruit", "everything", "anything"}
)
"""Words that name "everything not in the category"."""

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
