"""Feedback phrases of the heuristic agents: each changes exactly what it names."""

from __future__ import annotations

import pytest

from common.contracts.errors import AgentError
from common.contracts.skill import ParameterAssignment
from common.lib.providers.heuristic import HeuristicProvider
from services.agents.heuristic import HEURISTICS
from services.agents.heuristic.feedback import (
    refine_decomposition,
    refine_parameters,
    refine_skill,
)
from services.agents.prompting import AgentInputs, build_request
from services.sim_robot.sim import SimRobot
from tests.services.agents.scenes import render
from tests.services.agents.test_heuristic_agents import run_roles


@pytest.fixture(scope="module")
def scenes():
    with SimRobot() as robot:
        return {
            "ball_basket": render(robot, "ball_basket", 0),
            "erase_scribble": render(robot, "erase_scribble", 0),
            "unscrew_nut": render(robot, "unscrew_nut", 8),  # seed 8 has a silver nut too
        }


@pytest.fixture(scope="module")
def ball(scenes):
    scene = scenes["ball_basket"]
    decomposition, skill, parameters = run_roles("Put the ball into the basket", scene)
    return scene, decomposition, skill, parameters


def changes(before: ParameterAssignment, after: ParameterAssignment) -> dict:
    return {
        name: (before.values[name].value, after.values[name].value)
        for name in before.values
        if before.values[name].value != after.values[name].value
    }


def labels(scene) -> list[str]:
    return sorted(set(scene.observation.labels.values()))


@pytest.mark.parametrize(
    "phrase, expected",
    [
        ("higher", {"lift_height", "place_offset_ball"}),
        ("lower", {"lift_height", "place_offset_ball"}),
        ("lift the ball higher before moving", {"lift_height"}),
        ("let go of it higher: release higher", {"release_height_ball"}),
        ("slower", {"slow_speed", "carry_speed"}),
        ("faster please", {"slow_speed", "carry_speed"}),
        ("further left", {"place_offset_ball"}),
        ("put it a bit further forward", {"place_offset_ball"}),
        ("the ball went too far left", {"place_offset_ball"}),
    ],
)
def test_each_parameter_phrase_changes_only_its_target(ball, phrase, expected):
    scene, _, skill, parameters = ball
    revised = refine_parameters(parameters, phrase, skill, labels(scene))
    assert set(changes(parameters, revised)) == expected, phrase


def test_directions_and_amounts(ball):
    scene, _, skill, parameters = ball
    names = labels(scene)
    up = refine_parameters(parameters, "higher", skill, names)
    assert up.values["lift_height"].value == pytest.approx(
        parameters.values["lift_height"].value + 0.03
    )
    left = refine_parameters(parameters, "further left by 5 cm", skill, names)
    before, after = parameters.values["place_offset_ball"].value, left.values["place_offset_ball"]
    assert after.value[1] == pytest.approx(before[1] + 0.05)  # the robot's left is +y
    assert after.value[0] == before[0] and after.value[2] == before[2]
    back = refine_parameters(parameters, "further back", skill, names)
    assert back.values["place_offset_ball"].value[0] == pytest.approx(before[0] - 0.02)
    too_far = refine_parameters(parameters, "you put it 3 cm too far left", skill, names)
    assert too_far.values["place_offset_ball"].value[1] == pytest.approx(before[1] - 0.03)
    slower = refine_parameters(parameters, "slower", skill, names)
    assert slower.values["slow_speed"].value < parameters.values["slow_speed"].value


def test_force_phrases_change_forces_only(scenes):
    scene = scenes["erase_scribble"]
    _, skill, parameters = run_roles("Erase the red scribble", scene)
    names = labels(scene)
    harder = refine_parameters(parameters, "press harder", skill, names)
    assert set(changes(parameters, harder)) == {"press_force"}
    assert harder.values["press_force"].value == pytest.approx(
        1.5 * parameters.values["press_force"].value
    )
    softer = refine_parameters(parameters, "less force", skill, names)
    assert set(changes(parameters, softer)) == {"press_force", "contact_force"}
    plus = refine_parameters(parameters, "more force by 2 N", skill, names)
    assert plus.values["press_force"].value == pytest.approx(
        parameters.values["press_force"].value + 2.0
    )


def test_unknown_parameter_feedback_lists_the_phrases(ball):
    scene, _, skill, parameters = ball
    with pytest.raises(AgentError, match='"higher", "lower", "more force"'):
        refine_parameters(parameters, "be careful", skill, labels(scene))
    with pytest.raises(AgentError, match="no placeholder it applies to"):
        refine_parameters(parameters, "more force", skill, labels(scene))


def test_use_the_other_object_swaps_only_that_object(scenes):
    scene = scenes["unscrew_nut"]
    decomposition, skill, _ = run_roles("Unscrew the black nut", scene)
    swapped = refine_skill(skill, "use the other nut", scene.observation)
    before = {str(f) for f in skill.features()}
    after = {str(f) for f in swapped.features()}
    assert before - after == {"black_nut_top_center"}
    assert after - before == {"silver_nut_top_center"}
    assert [s.subtask for s in swapped.steps] == [s.subtask for s in skill.steps]
    assert [type(c) for s in swapped.steps for c in s.controllers] == [
        type(c) for s in skill.steps for c in s.controllers
    ]
    assert refine_skill(skill, "use the silver nut instead", scene.observation) == swapped
    renamed = refine_decomposition(decomposition, "use the other nut", scene.observation)
    assert all("black" not in s.name for s in renamed.subtasks)
    assert [s.name.replace("silver", "black") for s in renamed.subtasks] == [
        s.name for s in decomposition.subtasks
    ]


def test_skip_drops_only_the_named_subtasks(ball):
    scene, decomposition, _, _ = ball
    shorter = refine_decomposition(decomposition, "skip the retreat", scene.observation)
    assert [s.name for s in shorter.subtasks] == [
        s.name for s in decomposition.subtasks if "retreat" not in s.name
    ]


def test_no_other_object_is_a_clear_error(ball):
    scene, _, skill, _ = ball
    with pytest.raises(AgentError, match="no other visible object of the same kind"):
        refine_skill(skill, "use the other ball", scene.observation)
    with pytest.raises(AgentError, match="Parameter Setter"):
        refine_skill(skill, "higher", scene.observation)


def test_refinement_goes_through_the_provider_like_an_llm_would(ball):
    scene, _decomposition, skill, parameters = ball
    provider = HeuristicProvider("parameter_setter", HEURISTICS["parameter_setter"])
    inputs = AgentInputs(
        "Put the ball into the basket",
        scene.observation,
        lifted_skill=skill,
        previous=parameters,
        feedback="lift the ball higher before moving",
    )
    revised = provider.complete(build_request("parameter_setter", inputs)).value
    assert set(changes(parameters, revised)) == {"lift_height"}
