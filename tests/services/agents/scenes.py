"""Test support: rendered observations of the 14 task scenes, and paraphrases to try."""

from __future__ import annotations

from dataclasses import dataclass

from common.contracts.observation import Observation
from common.contracts.robot import ResetRequest, RobotState
from services.sim_robot.scenes import SCENES
from services.sim_robot.sim import SimRobot

EXTRA_PARAPHRASES: dict[str, tuple[str, ...]] = {
    "ball_basket": (
        "Could you please put the ball in the basket?",
        "I want you to drop the ball into the basket",
    ),
    "cube_drawer": (
        "Would you put the cube in the drawer, please?",
        "Please place the cube inside the open drawer",
    ),
    "phone_call": ("Please answer the phone call", "Could you lift the handset off its base?"),
    "iron_tie": ("Please iron the tie with the iron", "Could you smooth the tie out?"),
    "separate_objects": (
        "Sort the fruit into the white bowl and the other things into the pink container, please",
        "Please put all fruits in the white bowl and everything else in the pink container",
    ),
    "close_drawer": ("Please close the open drawer", "Could you push the drawer closed?"),
    "pour": (
        "Please grab the mug by its handle and pour the beads into the box",
        "Gently pour the cup's contents into the box",
    ),
    "ball_basket_obstacle": (
        "Please put the ball in the basket behind the wall",
        "Lift the ball over the wall and drop it into the basket",
    ),
    "erase_scribble": (
        "Please erase the red marks from the whiteboard",
        "Could you wipe off the red scribble?",
    ),
    "microwave": ("Please press the microwave's start button", "Could you start the microwave?"),
    "fix_typo": ("Please fix the typo in the word", "Could you correct the spelling?"),
    "unscrew_nut": (
        "Please unscrew the black nut from the bolt",
        "Could you loosen the black nut?",
    ),
    "cut": ("Please cut the dough in half with the knife", "Could you slice the dough?"),
    "sweep": (
        "Please sweep the rubbish into the dustpan",
        "Could you brush all the trash pieces into the dustpan?",
    ),
}
"""Per task, two more paraphrases (politeness, synonyms, word order) beyond the scene's own."""

FAMILY_OF: dict[str, str] = {
    "ball_basket": "place",
    "cube_drawer": "place",
    "phone_call": "pick_up",
    "iron_tie": "iron",
    "separate_objects": "sort",
    "close_drawer": "close_drawer",
    "pour": "pour",
    "ball_basket_obstacle": "place",
    "erase_scribble": "erase",
    "microwave": "press_button",
    "fix_typo": "fix_typo",
    "unscrew_nut": "unscrew",
    "cut": "cut",
    "sweep": "sweep",
}


@dataclass
class RenderedScene:
    """One scene at one seed: what the camera saw, and the simulator for ground truth."""

    task: str
    seed: int
    observation: Observation
    state: RobotState
    instructions: tuple[str, ...]
    truth: object  # the scene object (ground truth for tests only)


def render(robot: SimRobot, task: str, seed: int = 0) -> RenderedScene:
    """Reset ``robot`` to ``task``/``seed`` and capture its observation."""
    reply = robot.reset(ResetRequest(scene=task, seed=seed))
    instructions = SCENES[task].instructions + EXTRA_PARAPHRASES[task]
    return RenderedScene(task, seed, robot.observe(), reply.robot_state, instructions, robot.scene)
