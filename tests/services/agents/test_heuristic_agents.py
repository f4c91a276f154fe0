"""The heuristic agents on rendered views of the 14 task scenes.

For every task, the paper's instruction and five paraphrases go through the three roles as
the agents service runs them (build_request → heuristic provider → validated schema); the
resulting skill must compile against the scene's grounding (every placeholder assigned with
a unit, every feature one the scene grounds). Ground truth is read by the test only.
"""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.errors import AgentError
from common.contracts.robot import ResetRequest
from common.contracts.skill import Decomposition, LiftedSkill, ParameterAssignment
from common.lib.perception.burst import BURST_FRAMES, fuse_burst
from common.lib.providers.base import CompletionRequest, Message, TextPart
from common.lib.providers.heuristic import HeuristicProvider
from common.runtime.scene_views import as_seen
from services.agents.heuristic import HEURISTICS
from services.agents.heuristic.families import recognise
from services.agents.heuristic.measure import PALM_HALF_M, SceneMeasure
from services.agents.heuristic.rules_pick import PALM_ABOVE_TCP, grasp_tcp_z
from services.agents.heuristic.scene_facts import SceneFacts
from services.agents.heuristic.typo import find_typo, letter_of
from services.agents.prompting import AgentInputs, build_request
from services.agents.roles import ROLES
from services.compiler.compile import compile_program
from services.sim_robot.scenes import SCENES
from services.sim_robot.sim import SimRobot
from tests.services.agents.scenes import FAMILY_OF, RenderedScene, render
from tests.support.sim_truth import truth_grounding


@pytest.fixture(scope="module")
def scenes() -> dict[str, RenderedScene]:
    with SimRobot() as robot:
        return {task: render(robot, task, seed=0) for task in SCENES}


def light_request(role: str, inputs: AgentInputs) -> CompletionRequest:
    """The request ``build_request`` makes, without the prompt text and image (which the
    heuristic provider does not read): the same ``context``, cheaper to build."""
    return CompletionRequest(
        role=role,
        system="",
        messages=(Message("user", (TextPart(inputs.instruction),)),),
        schema=ROLES[role].schema,
        context={
            "instruction": inputs.instruction,
            "observation": inputs.observation,
            "labels": sorted(set(inputs.observation.labels.values())),
            "decomposition": inputs.decomposition,
            "lifted_skill": inputs.lifted_skill,
            "previous": inputs.previous,
            "feedback": inputs.feedback,
        },
    )


def run_roles(instruction: str, scene: RenderedScene, request=light_request):
    """The three heuristic roles in pipeline order, through their providers."""
    providers = {role: HeuristicProvider(role, fn) for role, fn in HEURISTICS.items()}
    inputs = AgentInputs(instruction, scene.observation)
    decomposition = providers["task_decomposer"].complete(request("task_decomposer", inputs))
    inputs = AgentInputs(instruction, scene.observation, decomposition=decomposition.value)
    skill = providers["skill_generator"].complete(request("skill_generator", inputs))
    inputs = AgentInputs(instruction, scene.observation, lifted_skill=skill.value)
    parameters = providers["parameter_setter"].complete(request("parameter_setter", inputs))
    return decomposition.value, skill.value, parameters.value


def test_build_request_carries_what_the_heuristics_read(scenes):
    """The full prompt request works as the light one does (the service sends the full one)."""
    scene = scenes["ball_basket"]
    full = run_roles(scene.instructions[0], scene, request=build_request)
    light = run_roles(scene.instructions[0], scene)
    assert full == light


@pytest.mark.parametrize("task", list(SCENES))
def test_every_instruction_and_paraphrase_gives_a_compilable_skill(task, scenes):
    scene = scenes[task]
    assert len(scene.instructions) >= 4  # the paper's instruction + at least 3 paraphrases
    grounding = truth_grounding(scene.truth, scene.state)
    signatures = set()
    for instruction in scene.instructions:
        labels = sorted(set(scene.observation.labels.values()))
        assert recognise(instruction, labels).family.name == FAMILY_OF[task], instruction
        decomposition, skill, parameters = run_roles(instruction, scene)
        assert isinstance(decomposition, Decomposition) and len(decomposition.subtasks) >= 2
        assert isinstance(skill, LiftedSkill) and isinstance(parameters, ParameterAssignment)
        assert [s.subtask for s in skill.steps] == [s.name for s in decomposition.subtasks]
        assert set(parameters.values) == set(skill.placeholders()), instruction
        program = compile_program(skill, parameters, grounding)
        assert len(program.steps) == len(skill.steps)
        signatures.add(tuple(str(c.render()) for step in skill.steps for c in step.controllers))
    # paraphrases of one task get the same skill
    assert len(signatures) == 1, task


def test_an_unknown_instruction_lists_the_families_and_how_to_use_an_llm(scenes):
    scene = scenes["ball_basket"]
    provider = HeuristicProvider("task_decomposer", HEURISTICS["task_decomposer"])
    request = build_request("task_decomposer", AgentInputs("Sing me a song", scene.observation))
    with pytest.raises(AgentError) as caught:
        provider.complete(request)
    message = str(caught.value)
    assert "'Sing me a song'" in message
    for family in ("place", "pour", "unscrew", "sweep", "fix_typo", "press_button"):
        assert f"- {family}:" in message
    assert "GTA2_AGENTS__TASK_DECOMPOSER__PROVIDER=anthropic" in message
    assert "ANTHROPIC_API_KEY" in message and "OPENAI_API_KEY" in message
    assert "BASE_URL" in message


def test_an_instruction_about_objects_not_in_view_names_the_visible_ones(scenes):
    scene = scenes["ball_basket"]
    with pytest.raises(AgentError, match="visible objects: ball, basket"):
        run_roles("Put the banana into the bowl", scene)


def test_the_sort_plan_sends_each_object_to_its_container(scenes):
    scene = scenes["separate_objects"]
    decomposition, _, _ = run_roles(scene.instructions[0], scene)
    fruit = {"apple", "orange", "lemon", "banana", "pear"}
    moves = [s for s in decomposition.subtasks if s.name.startswith("move_")]
    assert len(moves) == 4
    for move in moves:
        target = "white_bowl" if any(f in move.name for f in fruit) else "pink_container"
        assert move.name.endswith(f"over_{target}"), move.name


def test_an_object_the_open_fingers_would_not_clear_is_left_where_it_is():
    """Realistic seed 14001 sets a mug (8 cm across; 7.5 cm of it seen) among the objects to
    sort: with 8.6 cm between the open fingers, a pad would have under 7 mm to spare each side
    of a centre placed from one noisy view, so the plan leaves it and says why; the soda can
    (6 cm seen) is still sorted."""
    instruction = SCENES["separate_objects"].instructions[0]
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="separate_objects", seed=14001, condition="realistic"))
        inputs = AgentInputs(instruction, robot.observe())
    decomposition = HEURISTICS["task_decomposer"](light_request("task_decomposer", inputs))
    names = [s.name for s in decomposition.subtasks]
    assert "grasp_can" in names and not any("mug" in n for n in names)
    assert "the mug (7.5 cm across: the open fingers (8.6 cm apart)" in decomposition.rationale


def test_the_pinch_turns_the_palm_off_a_drawer_opened_beside_the_cube():
    """Realistic seed 17009 puts the cube beside the opened drawer: pinched across its
    narrowest width the pads come down clear but the palm (11 cm along the pinch) lands on
    the drawer's side; the grasp turns so that the palm is clear too."""
    instruction = SCENES["cube_drawer"].instructions[0]
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="cube_drawer", seed=17009, condition="realistic"))
        frames = [robot.observe() for _ in range(BURST_FRAMES)]
    observation = as_seen(fuse_burst(frames), 0.0)
    inputs = AgentInputs(instruction, observation)
    decomposition = HEURISTICS["task_decomposer"](light_request("task_decomposer", inputs))
    inputs = AgentInputs(instruction, observation, decomposition=decomposition)
    skill = HEURISTICS["skill_generator"](light_request("skill_generator", inputs))
    inputs = AgentInputs(instruction, observation, decomposition=decomposition, lifted_skill=skill)
    params = HEURISTICS["parameter_setter"](light_request("parameter_setter", inputs))
    measure = SceneMeasure(observation)
    cube = measure.size("cube")
    palm_bottom = grasp_tcp_z(SceneFacts(measure, skill, "place"), "cube") + PALM_ABOVE_TCP

    def under_palm(yaw: float) -> float:
        centre = cube.center[:2]
        return measure.obstacle_height("cube", centre, yaw, (0.0,), half_m=PALM_HALF_M)

    assert under_palm(cube.width_yaw) > palm_bottom + 0.02  # the narrow pinch: on the drawer
    assert under_palm(params.values["grasp_yaw_cube"].value) <= palm_bottom


def test_objects_sharing_a_container_come_down_beside_a_bar_not_on_it(scenes):
    """Seed 0 puts a marker (a bar) and a rubber duck into the pink container: they come
    down in a row across the marker as it is carried (its pinch direction), clear of it."""
    _, _, params = run_roles(scenes["separate_objects"].instructions[0], scenes["separate_objects"])
    values = params.values
    row = np.subtract(values["place_offset_rubber_duck"].value, values["place_offset_marker"].value)
    yaw = values["grasp_yaw_marker"].value
    assert np.linalg.norm(row[:2]) >= 0.06
    assert abs(np.cos(yaw) * row[1] - np.sin(yaw) * row[0]) < 1e-3  # along the pinch


def test_a_wall_in_view_adds_a_lift_over_it(scenes):
    plain, _, _ = run_roles("Put the ball into the basket", scenes["ball_basket"])
    walled, _skill, params = run_roles(
        "Put the ball into the basket", scenes["ball_basket_obstacle"]
    )
    assert "lift_ball_over_wall" in [s.name for s in walled.subtasks]
    assert "lift_ball_over_wall" not in [s.name for s in plain.subtasks]
    truth = scenes["ball_basket_obstacle"].truth.ground_truth_keypoints()
    over = params.values["place_offset_ball"].value[2] + truth["basket_rim_center"][2]
    assert over > truth["wall_top_center"][2] + 0.03  # carried well above the wall


def test_the_typo_is_found_from_the_view(scenes):
    scene = scenes["fix_typo"]
    typo = find_typo(SceneMeasure(scene.observation))
    truth = scene.truth
    assert typo.word == truth.word
    assert letter_of(typo.wrong) == truth.wrong
    assert letter_of(typo.spare) == truth.word[truth.typo_index]


def test_grasp_heights_keep_fingers_off_the_support(scenes):
    _, _, params = run_roles("Unscrew the black nut", scenes["unscrew_nut"])
    truth = scenes["unscrew_nut"].truth.ground_truth_keypoints()
    tcp_z = truth["black_nut_top_center"][2] + params.values["grasp_offset_black_nut"].value[2]
    plate_top = 0.01
    assert tcp_z - 0.015 > plate_top  # fingertips above the bolt's plate
    assert tcp_z - 0.015 < truth["black_nut_top_center"][2] - 0.008  # and around the nut


def test_gently_slows_the_pour(scenes):
    _, _, gentle = run_roles("Gently pour the cup's contents into the box", scenes["pour"])
    _, _, plain = run_roles("Empty the cup into the box", scenes["pour"])
    assert gentle.values["slow_speed"].value < plain.values["slow_speed"].value
    assert np.isfinite(gentle.values["pour_angles"].value).all()


def test_a_skill_for_other_objects_gets_a_clear_error_from_the_parameter_setter(scenes):
    """Reusing a fix_typo skill in a scene of another word: the letters it names are gone."""
    written_for = scenes["fix_typo"]
    _, skill, _ = run_roles(written_for.instructions[0], written_for)
    with SimRobot() as robot:
        other = render(robot, "fix_typo", seed=1)
    assert {letter_of(label) for label in other.observation.labels.values()} != {
        letter_of(label) for label in written_for.observation.labels.values()
    }
    with pytest.raises(AgentError, match=r"objects not in this view: letter_block_.*visible: "):
        HEURISTICS["parameter_setter"](
            light_request(
                "parameter_setter",
                AgentInputs(other.instructions[0], other.observation, lifted_skill=skill),
            )
        )


def test_an_object_set_down_is_let_go_with_the_fingers_just_off_it(scenes):
    """Releases after lowering into the container open 3 cm wider than the grasp; the
    unscrewing strokes let go of the nut all the way (the wrist turns back between them)."""
    _, skill, params = run_roles(
        scenes["separate_objects"].instructions[0], scenes["separate_objects"]
    )
    releases = [s for s in skill.steps if s.subtask.startswith("release_")]
    assert releases and all(
        c.by == "$release_opening"
        for s in releases
        for c in s.controllers
        if c.type == "GripperControl"
    )
    assert params.values["release_opening"].value == pytest.approx(0.03)
    _, unscrew, _ = run_roles("Unscrew the black nut", scenes["unscrew_nut"])
    grippers = [c for s in unscrew.steps for c in s.controllers if c.type == "GripperControl"]
    assert grippers and all(c.by is None for c in grippers)
