"""Attribution from evidence on failures made in the simulator (real MuJoCo, the heuristic
agents, the geometric Vision Module, the executor): a grounding shifted off the ball, a
wrong placeholder value and a missing step are each blamed on the stage that made them."""

from __future__ import annotations

import pytest

from clients.bench.attribution import Attribution, attribute
from common.contracts.messages import RunDetail, RunInfo
from common.contracts.robot import ResetRequest
from common.runtime.settings import load_settings
from services.compiler.compile import compile_program
from services.executor.runner import ProgramRunner
from services.sim_robot.grounding_error import grounding_errors
from services.sim_robot.sim import SimRobot
from tests.support import samples
from tests.support.heuristic import Made, heuristic_made

SCENE, SEED = "ball_basket", 0


@pytest.fixture(scope="module")
def robot():
    with SimRobot() as sim:
        yield sim


@pytest.fixture(scope="module")
def made(robot) -> Made:
    return heuristic_made(robot, SCENE, SEED)


def blame(robot, made: Made, **changed) -> Attribution | None:
    """Run ``made`` with ``changed`` parts in a fresh world; the attribution of the outcome,
    the evaluator's grounding errors included."""
    parts = {
        "skill": made.skill,
        "parameters": made.parameters,
        "grounding": made.grounding,
        **changed,
    }
    settings = load_settings()
    reply = robot.reset(ResetRequest(scene=SCENE, seed=SEED))
    truth = (robot.scene.ground_truth_keypoints(), robot.scene.ground_truth_axes())
    program = compile_program(
        parts["skill"], parts["parameters"], parts["grounding"], settings.safety
    )
    execution = ProgramRunner(robot, settings.executor).run(program, reply.robot_state)
    evaluation = robot.evaluate()
    evaluation.metrics.update(grounding_errors(parts["grounding"], *truth))
    info = RunInfo(run_id="r1", request=samples.request(), created_at=samples.NOW)
    detail = RunDetail(run=info, artifacts=[], errors=[], feedback=[])
    return attribute(
        detail, execution, evaluation, decomposition=made.decomposition, lifted=parts["skill"]
    )


def test_the_run_as_made_succeeds(robot, made):
    assert blame(robot, made) is None


def test_a_grounding_off_the_ball_is_the_vision_modules(robot, made):
    name = next(k for k in made.grounding.keypoints if k.startswith("ball_"))
    keypoint = made.grounding.keypoints[name]
    x, y, z = keypoint.position
    shifted = made.grounding.model_copy(deep=True)
    shifted.keypoints[name] = keypoint.model_copy(update={"position": (x + 0.06, y, z)})
    got = blame(robot, made, grounding=shifted)
    assert got is not None and got.stage == "vision", got
    assert f"{name} grounded 6.0 cm (tolerance 2 cm) off the truth" in got.reason


def test_a_wrong_value_on_a_right_grounding_is_the_parameter_setters(robot, made):
    values = made.parameters.model_copy(deep=True)
    name = next(n for n in values.values if n.startswith("place_offset"))
    x, y, z = values.values[name].value
    values.values[name] = values.values[name].model_copy(update={"value": [x + 0.2, y, z]})
    got = blame(robot, made, parameters=values)
    assert got is not None and got.stage == "parameter_setter", got
    assert got.outcome == "goal_not_reached"


def test_a_missing_step_is_the_skill_generators(robot, made):
    release = next(s.name for s in made.decomposition.subtasks if s.name.startswith("release"))
    skill = made.skill.model_copy(deep=True)
    skill.steps = [step for step in skill.steps if step.subtask != release]
    got = blame(robot, made, skill=skill)
    assert got is not None and got.stage == "skill_generator", got
    assert f"no step for subtask(s) {release}" in got.reason
