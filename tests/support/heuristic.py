"""Test support: what the heuristic agents and the geometric Vision Module make of one scene,
in process (reset, one ideal frame, the three roles, the grounding)."""

from __future__ import annotations

from dataclasses import dataclass

from common.contracts.grounding import Grounding
from common.contracts.robot import ResetRequest
from common.contracts.skill import Decomposition, LiftedSkill, ParameterAssignment
from common.runtime.settings import load_settings
from services.agents.heuristic.decomposer import decompose
from services.agents.heuristic.parameter_setter import assign
from services.agents.heuristic.skill_generator import generate
from services.grounding.grounder import GroundingContext
from services.grounding.vision import VisionModule
from services.sim_robot.sim import SimRobot


@dataclass
class Made:
    """A scene's instruction and the artifacts made for it."""

    instruction: str
    decomposition: Decomposition
    skill: LiftedSkill
    parameters: ParameterAssignment
    grounding: Grounding


def heuristic_made(sim: SimRobot, scene: str, seed: int) -> Made:
    """The heuristic pipeline's artifacts for ``scene``/``seed`` (ideal sensing); the robot
    is left reset to that scene."""
    sim.reset(ResetRequest(scene=scene, seed=seed))
    observation = sim.observe()
    instruction = sim.scene.instructions[0]
    decomposition = decompose(instruction, observation)
    skill = generate(instruction, observation, decomposition)
    parameters = assign(instruction, observation, skill)
    grounding = VisionModule(load_settings().grounding).ground(skill, GroundingContext(observation))
    return Made(instruction, decomposition, skill, parameters, grounding.grounding)
