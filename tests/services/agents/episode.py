"""Test support: one episode of the heuristic agents in the simulator, end to end.

reset → observe → the three heuristic roles → grounding (the geometric Vision Module, or
simulator truth) → compile → ``ProgramRunner`` → the scene's predicate. Used by
``test_skills_in_sim.py`` and ``tests/benchmarks/bench_heuristic_tasks.py``.
"""

from __future__ import annotations

import time

from common.contracts.robot import ResetRequest, SensingCondition
from common.lib.perception.burst import fuse_burst, take_burst
from common.runtime.scene_views import as_seen
from common.runtime.settings import load_settings
from services.agents.heuristic.decomposer import decompose
from services.agents.heuristic.parameter_setter import assign
from services.agents.heuristic.skill_generator import generate
from services.compiler.compile import compile_program
from services.executor.runner import ProgramRunner, Regrounder
from services.grounding.grounder import GroundingContext
from services.grounding.vision import VisionModule
from services.sim_robot.sim import SimRobot
from tests.support.sim_truth import truth_grounding


def run_one(
    robot: SimRobot,
    task: str,
    seed: int,
    instruction: int,
    truth: bool,
    condition: SensingCondition = "ideal",
    regrounder: Regrounder | None = None,
) -> dict:
    """One episode; returns what happened. The view is what the pipeline grounds on: one
    frame in the ideal condition, a fused burst with its instances named in the realistic
    one. ``regrounder``: asked at every subtask boundary (the executor's re-grounding)."""
    settings = load_settings()
    reply = robot.reset(ResetRequest(scene=task, seed=seed, condition=condition))
    if condition == "ideal":
        observation = robot.observe()
    else:
        observation = as_seen(fuse_burst(take_burst(robot.observe)), settings.robot.table_z_m)
    text = robot.scene.instructions[instruction]
    started = time.perf_counter()
    decomposition = decompose(text, observation)
    skill = generate(text, observation, decomposition)
    parameters = assign(text, observation, skill)
    agents_s = time.perf_counter() - started
    if truth:
        grounding = truth_grounding(robot.scene, reply.robot_state)
    else:
        grounding = VisionModule(settings.grounding).ground(skill, GroundingContext(observation))
        grounding = grounding.grounding
    program = compile_program(skill, parameters, grounding, settings.safety)
    started = time.perf_counter()
    runner = ProgramRunner(robot, settings.executor)
    runner.regrounder = regrounder
    execution = runner.run(program, reply.robot_state)
    evaluation = robot.evaluate()
    return {
        "success": evaluation.success,
        "status": execution.status,
        "reason": execution.reason,
        "sim_s": execution.sim_time_s,
        "wall_s": time.perf_counter() - started,
        "agents_s": agents_s,
        "metrics": evaluation.metrics,
        "subtasks": [subtask.name for subtask in decomposition.subtasks],
        "parameters": {name: value.value for name, value in parameters.values.items()},
    }
