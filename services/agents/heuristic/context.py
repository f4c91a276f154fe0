"""What the Skill Generator knows while it turns subtasks into steps, one after the other.

The context carries the recognised task family, the visible labels, the tool in hand (seen
in the observation), what an earlier step grasped, and the draft being written. Keypoint
choices that depend on the family live here so that every step builder agrees on them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from common.contracts.errors import AgentError
from common.lib.perception.words import SYNONYMS, slug, words_of
from services.agents.heuristic.draft import SkillDraft, keypoint
from services.agents.heuristic.subtasks import ReadSubtask
from services.agents.heuristic.vocabulary import DEFAULT_TOOL_PART, TOOL_PARTS

CONTAINER_WORDS = frozenset(
    {"basket", "drawer", "bowl", "container", "box", "bin", "tray", "pan", "dustpan", "cup"}
)
OBSTACLE_WORDS = frozenset(SYNONYMS["wall"]) | {"wall"}


def is_obstacle(label: str) -> bool:
    """True for labels that name something to keep clear of (a wall)."""
    return bool(set(words_of(label)) & OBSTACLE_WORDS)


def is_container(label: str) -> bool:
    """True for labels that name something objects go into."""
    return bool(set(words_of(label)) & CONTAINER_WORDS)


@dataclass
class SkillContext:
    """State of the Skill Generator across the subtasks of one skill."""

    family: str
    labels: tuple[str, ...]
    instruction: tuple[str, ...]
    tool: str | None = None
    held: str | None = None
    set_down: bool = False
    """The held object has been lowered onto or into its target (a release lets go of it
    there, among whatever stands beside it)."""
    draft: SkillDraft = field(default_factory=SkillDraft)
    handle_grasp: bool = False

    # --- objects -------------------------------------------------------------------------
    @property
    def obstacle(self) -> str | None:
        """A visible obstacle (wall), if any."""
        return next((label for label in self.labels if is_obstacle(label)), None)

    def require(self, sub: ReadSubtask, what: str, candidates: list[str]) -> str:
        """The first of ``candidates``, or an AgentError saying the subtask names none."""
        if candidates:
            return candidates[0]
        visible = ", ".join(label for label in self.labels if label not in ("table", "robot"))
        raise AgentError(
            f"subtask {sub.name!r} ({sub.description!r}) names no {what}; visible: {visible}",
            hint="name the object by its label in the subtask's name or description",
        )

    def object_of(self, sub: ReadSubtask) -> str:
        """The object a subtask acts on: its first mention that is not the tool."""
        return self.require(sub, "object", [o for o in sub.objects if o != self.tool])

    def target_of(self, sub: ReadSubtask) -> str:
        """Where a held object goes: a mentioned container, else any other mentioned object."""
        others = [o for o in sub.objects if o not in (self.held, self.tool)]
        if not is_obstacle_only(others):
            others = [o for o in others if not is_obstacle(o)]
        containers = [o for o in others if is_container(o)]
        return self.require(sub, "target", containers or others)

    def slow_speed(self) -> str:
        """The ``$slow_speed`` placeholder of slow moves near objects (declared once)."""
        return self.draft.param("slow_speed", "speed", "speed of slow moves near objects")

    # --- keypoints -----------------------------------------------------------------------
    def grasp_point(self, label: str) -> str:
        """The keypoint the gripper closes on for ``label``."""
        if self.family == "unscrew":
            return keypoint(label, "top_center")
        if self.handle_grasp and is_container(label):
            return keypoint(label, "handle_center")
        return keypoint(label, "body_center")

    def held_point(self) -> str:
        """The keypoint of the held object that is steered (a cup pours from its rim)."""
        if self.held is None:
            raise AgentError("a carrying step comes before any grasp; grasp the object first")
        if self.family == "pour" and is_container(self.held):
            return keypoint(self.held, "rim_center")
        return self.grasp_point(self.held)

    def place_point(self, label: str) -> str:
        """The keypoint of a container or support that a held object is put into or onto."""
        if "dustpan" in words_of(label):
            return keypoint(label, "inside_center")
        if is_container(label):
            return keypoint(label, "rim_center")
        return keypoint(label, "body_center")

    def tool_point(self) -> str:
        """The working-face keypoint of the tool in hand."""
        if self.tool is None:
            raise AgentError(
                f"the {self.family} skill needs a tool in the gripper, but the camera shows "
                "none in hand",
                hint="mount the tool in the gripper before submitting the task",
            )
        return keypoint(self.tool, TOOL_PARTS.get(slug(self.tool), DEFAULT_TOOL_PART))


def is_obstacle_only(labels: list[str]) -> bool:
    """True if every label in ``labels`` is an obstacle (then an obstacle is the target)."""
    return bool(labels) and all(is_obstacle(label) for label in labels)
