"""Binding an instruction's words to the visible objects each family needs.

A :class:`Binding` holds the normalised instruction, the visible labels and the scene
measurements, and answers the questions the plans ask: which object is to be moved and
where to, which tool is in hand, which container takes which category. A question it cannot
answer from what is visible is an AgentError that lists the visible labels.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from common.contracts.errors import AgentError, GroundingError
from common.lib.perception.labels import Mention, find_mentions, naming_labels
from common.lib.perception.words import CATEGORIES, in_category, words_of
from services.agents.heuristic.context import is_container, is_obstacle
from services.agents.heuristic.families import DESTINATION_WORDS
from services.agents.heuristic.measure import SceneMeasure
from services.agents.heuristic.vocabulary import COMPLEMENT_WORDS

IGNORED = ("table", "robot")
LYING_MARGIN_M = 0.02
"""An object lies on another when its footprint centre is over the other's, to this much."""
LYING_PERCENTILE = 10.0
"""An object lies on another when this percentile of its points' heights is above the
other's mid-height."""
SUPPORT_WORDS = frozenset({"base", "stand", "holder", "cradle", "dock", "bolt", "board"})


@dataclass
class Binding:
    """The instruction's objects, resolved against one observation."""

    instruction: str
    tokens: tuple[str, ...]
    measure: SceneMeasure

    @property
    def labels(self) -> tuple[str, ...]:
        return self.measure.labels

    @cached_property
    def objects(self) -> tuple[str, ...]:
        """Visible labels other than table and robot."""
        return tuple(label for label in self.labels if label not in IGNORED)

    @cached_property
    def mentions(self) -> list[Mention]:
        return find_mentions(self.tokens, self.labels, exclude=IGNORED)

    @cached_property
    def tool(self) -> str | None:
        """The object in the gripper at capture time (a tool in hand), if any."""
        return self.measure.in_hand()

    def fail(self, what: str) -> AgentError:
        """An AgentError: ``what`` cannot be found among the visible objects."""
        return AgentError(
            f"cannot tell {what} in {self.instruction!r}; visible objects: "
            f"{', '.join(self.objects) or 'none'}",
            hint="name the object as the camera's segmentation labels it",
        )

    def _destination_index(self) -> int:
        for i, token in enumerate(self.tokens):
            if token in DESTINATION_WORDS and any(m.start > i for m in self.mentions):
                return i
        return len(self.tokens)

    def _best(self, mentions: list[Mention], prefer_movable: bool = True) -> str | None:
        """The best mention: highest score, earliest; movable parts before supports."""
        if not mentions:
            return None
        top = max(m.score for m in mentions)
        best = [m for m in mentions if m.score == top]
        first = min(m.start for m in best)
        tied = [m.label for m in best if m.start == first]
        if prefer_movable:
            tied.sort(key=lambda label: bool(set(words_of(label)) & SUPPORT_WORDS))
        return tied[0]

    def moved_object(self, prefer: Callable[[str], bool] | None = None) -> str:
        """The object to pick up: the best mention before the destination, not a tool (of
        those that satisfy ``prefer`` if any do: a cup to pour from is a container)."""
        cut = self._destination_index()
        before = [m for m in self.mentions if m.start < cut and m.label != self.tool]
        before = [m for m in before if not is_obstacle(m.label)]
        if prefer is not None and any(prefer(m.label) for m in before):
            before = [m for m in before if prefer(m.label)]
        found = self._best(before)
        if found is None:
            raise self.fail("which object to move")
        return self._lifted_part(found, before)

    def _lifted_part(self, found: str, mentions: list[Mention]) -> str:
        """What picking ``found`` up lifts: an object lying on it that the same words name
        too ("phone" names the detector's phone and the handset resting on it: picking the
        phone up lifts the handset off its base), else ``found`` itself."""
        mention = next(m for m in mentions if m.label == found)
        phrase = " ".join(self.tokens[mention.start : mention.end])
        named = [label for label in naming_labels(phrase, self.objects) if label != found]
        if not named:
            return found
        return next((label for label in named if self._lies_on(label, found)), found)

    def _lies_on(self, upper: str, lower: str) -> bool:
        """``upper`` lies on ``lower``: its lowest visible point is above ``lower``'s
        mid-height and its footprint centre over ``lower``'s footprint."""
        try:
            top, base = self.measure.size(upper), self.measure.size(lower)
        except GroundingError:
            return False
        if upper in base.hidden_by:
            return True
        # a low percentile, not the extents' 0.5th: a detector's mask grown by a pixel or two
        # spills onto the table around the object, and those few points would set its bottom
        lowest = float(np.percentile(self.measure.points(upper).points[:, 2], LYING_PERCENTILE))
        if lowest <= 0.5 * (base.support_z + base.top_z):
            return False
        rect = base.footprint
        outside = np.abs(rect.local(top.footprint_center[None, :])[0]) - rect.half
        return bool(np.all(outside <= LYING_MARGIN_M))

    def destination(self, moved: str | None = None) -> str:
        """Where the object goes: the first container mentioned after a destination word."""
        cut = self._destination_index()
        after = [m for m in self.mentions if m.start > cut and m.label != moved]
        after = [m for m in after if not is_obstacle(m.label)]
        containers = [m for m in after if is_container(m.label)]
        chosen = containers or after
        if not chosen:
            raise self.fail("where to put it")
        return chosen[0].label

    def obstacle(self) -> str | None:
        """A visible obstacle (wall) to carry things over, if any."""
        return next((label for label in self.objects if is_obstacle(label)), None)

    def with_words(self, words: set[str], *, mentioned_first: bool = True) -> list[str]:
        """Visible labels any of ``words`` names (by the perception library's rule: "board"
        names the whiteboard and the cutting board), mentioned ones first."""
        named = {label for word in words for label in naming_labels(word, self.objects)}
        found = [label for label in self.objects if label in named]
        if mentioned_first:
            said = [m.label for m in self.mentions]
            found.sort(key=lambda label: said.index(label) if label in said else len(said))
        return found

    def mentioned(self, exclude: tuple[str, ...] = ()) -> list[str]:
        """Mentioned labels, in order, unique, without ``exclude``."""
        labels = [m.label for m in self.mentions if m.label not in exclude]
        return list(dict.fromkeys(labels))

    def category_split(self) -> tuple[str, str, str]:
        """(category word, its container, the other container) of a sorting instruction."""
        category = next((t for t in self.tokens if t in CATEGORIES), None)
        if category is None:
            raise self.fail("which category to sort by")
        cat_index = self.tokens.index(category)
        rest_index = next(
            (i for i, t in enumerate(self.tokens) if t in COMPLEMENT_WORDS and i != cat_index),
            None,
        )
        containers = [m for m in self.mentions if is_container(m.label)]

        def after(index: int) -> str | None:
            return next((m.label for m in containers if m.start > index), None)

        mine = after(cat_index)
        other = after(rest_index) if rest_index is not None else None
        if mine is None or other is None or mine == other:
            raise self.fail("which container takes which objects")
        return category, mine, other

    def in_category(self, label: str, category: str) -> bool:
        """True if ``label`` names a member of ``category`` (e.g. a fruit)."""
        return in_category(label, category)
