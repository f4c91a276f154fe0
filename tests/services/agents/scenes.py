"""Test support: rendered observations of the 14 task scenes, and paraphrases to try."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from common.contracts.observation import Observation
from common.contracts.robot import ResetRequest, RobotState
from services.sim_robot.scenes import SCENES
from services.sim_robot.sim import SimRobot

TASKS: dict[str, dict] = json.loads(
    (Path(__file__).parent / "paraphrases.json").read_text(encoding="utf-8")
)
"""Per task: the family the heuristic agents must recognise and two more paraphrases
(politeness, synonyms, word order) beyond the scene's own instructions."""
EXTRA_PARAPHRASES: dict[str, tuple[str, ...]] = {
    task: tuple(entry["paraphrases"]) for task, entry in TASKS.items()
}
FAMILY_OF: dict[str, str] = {task: entry["family"] for task, entry in TASKS.items()}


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
