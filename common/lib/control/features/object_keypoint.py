"""``<object>_<part>_<location>``: a keypoint on a scene object (grounded)."""

from __future__ import annotations

import re
from typing import Literal

from common.lib.control.features.base import KeypointFeature, Pattern, PromptRow

_WORD = r"[a-z0-9]+(?:-[a-z0-9]+)*"
NAME = re.compile(rf"^{_WORD}(?:_{_WORD})+$")
"""Lower-case words joined by ``_``; a combined location joins words with ``-``."""


class ObjectKeypoint(KeypointFeature):
    """A keypoint on a scene object, named ``<object>_<part>_<location>`` (m, base frame).

    Which leading tokens name the object is decided by the Vision Module against the
    visible labels.
    """

    kind: Literal["object_keypoint"] = "object_keypoint"
    name: str

    role = "grounded"
    syntax = Pattern(NAME, "<object>_<part>_<location>", lambda text: ObjectKeypoint(name=text))
    prompt = PromptRow(
        "`<object>_<part>_<location>`",
        "a keypoint on a scene object, lower case, words joined by `_`: the object's label "
        "words, then a part, then a location, e.g. `ball_body_center`, `basket_inside_bottom`, "
        "`white_bowl_rim_front`, `red_scribble_middle_center`; a combined location joins words "
        "with `-` (`table_surface_front-left`)",
    )
    order = 20

    def __str__(self) -> str:
        return self.name

    @property
    def tokens(self) -> tuple[str, ...]:
        """The ``_``-separated words of the name."""
        return tuple(self.name.split("_"))
