"""Role prompts: what each role's request carries, and the shared library's fidelity."""

from __future__ import annotations

import dataclasses
import json
import re

import numpy as np
import pytest

from common.contracts.controllers import CONTROLLER_TYPES
from common.contracts.errors import AgentError, ConfigError
from common.contracts.skill import Decomposition, LiftedSkill, ParameterAssignment
from common.lib.control.controllers import CONTROLLERS
from common.lib.perception.pointcloud import SceneCloud
from common.lib.perception.scene_measure import measure_scene
from common.lib.providers.base import ImagePart, TextPart
from common.lib.providers.heuristic import HeuristicProvider
from common.lib.providers.images import observation_png, sha256_hex
from common.runtime.scene_views import as_seen
from services.agents import prompting
from services.agents.prompting import AgentInputs, build_request, fill
from services.agents.roles import LIBRARY_FILE, ROLES
from services.sim_robot.sim import SimRobot
from tests.services.agents.scenes import render
from tests.support.samples import (
    decomposition,
    lifted_skill,
    lifted_skill_of,
    observation_sample,
)

INSTRUCTION = "Put the ball into the basket"


def inputs(**extra) -> AgentInputs:
    return AgentInputs(
        instruction=INSTRUCTION,
        observation=observation_sample(),
        decomposition=decomposition(),
        lifted_skill=lifted_skill(),
        **extra,
    )


@pytest.mark.parametrize("role", list(ROLES))
def test_every_role_request_carries_library_instruction_labels_and_image(role):
    request = build_request(role, inputs())
    assert request.role == role and request.schema is ROLES[role].schema
    assert ROLES[role].title in request.system
    for controller in CONTROLLER_TYPES:
        assert controller in request.system
    assert "surface_normal(k)" in request.system and "eef_tcp" in request.system
    assert "{{" not in request.system

    (message,) = request.messages
    before, image, after = message.parts
    assert isinstance(image, ImagePart) and isinstance(before, TextPart)
    assert image.png == observation_png(observation_sample())
    assert f'"{INSTRUCTION}"' in before.text
    assert "ball, basket, table" in before.text
    assert "64×48" in before.text
    assert "{{" not in before.text + after.text
    assert "previous" not in after.text.lower()
    assert request.context["instruction"] == INSTRUCTION
    assert request.context["labels"] == ["ball", "basket", "table"]
    assert request.context["observation"] is not None


def test_skill_generator_reads_the_subtasks():
    request = build_request("skill_generator", inputs())
    text = request.messages[0].text()
    for i, subtask in enumerate(decomposition().subtasks, 1):
        assert f"{i}. {subtask.name}: {subtask.description}" in text


def test_parameter_setter_reads_the_skill_placeholders_units_and_limits():
    request = build_request("parameter_setter", inputs())
    text = request.messages[0].text()
    assert "PosAlign(eef_tcp, ball_body_center, axis=world_z, offset=$hover_height)" in text
    assert "- $hover_height: length, scalar; units: m, cm, mm" in text
    assert "- $force: force, scalar; units: N" in text
    assert "- $approach_time: time, scalar; units: s, ms" in text
    assert "at most 30 N" in request.system


def test_refinement_adds_previous_output_and_feedback():
    previous = ParameterAssignment.model_validate(
        {"values": {"hover_height": {"value": 5, "unit": "cm"}}}
    )
    feedback = "lift the ball higher before moving"
    request = build_request("parameter_setter", inputs(previous=previous, feedback=feedback))
    after = request.messages[0].parts[-1].text
    assert f'"{feedback}"' in after
    assert json.dumps(previous.model_dump(mode="json"), indent=1) in after
    assert after.index("The placeholders to fill") < after.index("Your previous assignment")


@pytest.mark.parametrize(
    "extra, problem",
    [
        ({"feedback": "higher"}, "both its previous output and the feedback"),
        ({"previous": decomposition()}, "both its previous output and the feedback"),
        ({"previous": decomposition(), "feedback": "x"}, "must be a ParameterAssignment"),
    ],
)
def test_refinement_inputs_are_checked(extra, problem):
    with pytest.raises(AgentError, match=problem):
        build_request("parameter_setter", inputs(**extra))


def test_missing_upstream_input_is_an_agent_error():
    bare = AgentInputs(instruction=INSTRUCTION, observation=observation_sample())
    with pytest.raises(AgentError, match="needs the decomposition"):
        build_request("skill_generator", bare)
    with pytest.raises(AgentError, match="needs the lifted skill"):
        build_request("parameter_setter", bare)


def test_braces_in_user_text_are_not_slots():
    request = build_request(
        "task_decomposer",
        AgentInputs(instruction="write {{image}} on the board", observation=observation_sample()),
    )
    assert len(request.messages[0].images()) == 1
    assert "write {{image}} on the board" in request.messages[0].text()


def test_unknown_slot_is_a_config_error_naming_it():
    with pytest.raises(ConfigError, match=r"unknown prompt slot \{\{colour\}\}"):
        fill("pick the {{colour}} one", {"instruction": "x"}, where="test")


def test_library_names_every_controller_field_and_feature_form():
    library = prompting.library_sections()
    table = library["controller_library"]
    for type_name in CONTROLLER_TYPES:
        fields = [f for f in CONTROLLERS[type_name].model_fields if f != "type"]
        assert f"`{type_name}({', '.join(fields)})`" in table, type_name
    vocabulary = library["feature_vocabulary"]
    for form in (
        "eef_tcp",
        "eef_x",
        "world_z",
        "surface_normal(k)",
        "edge_tangent(k)",
        "along(k1,k2)",
        "crossprod(a1,a2)",
        "`-a`",
        "<object>_<part>_<location>",
    ):
        assert form in vocabulary, form


def test_the_library_tables_have_one_row_per_kind_in_order():
    controller_rows = prompting.controller_table().splitlines()[2:]
    assert [row.split("`")[1].split("(")[0] for row in controller_rows] == list(CONTROLLER_TYPES)
    feature_rows = prompting.feature_table().splitlines()[2:]
    assert feature_rows[0].startswith("| `eef_tcp` |") and feature_rows[-1].startswith("| `-a` |")
    assert "{{" not in "".join(prompting.library_sections().values())


def test_library_examples_are_valid_skill_json():
    library = LIBRARY_FILE.read_text() + "".join(
        spec.prompt_file.read_text() for spec in ROLES.values()
    )
    blocks = re.findall(r"```json\n(.*?)```", library, re.DOTALL)
    assert len(blocks) >= 2
    for block in blocks:
        step = json.loads(block)
        names = {p.lstrip("$") for p in re.findall(r'"(\$[a-z_]+)"', block)}
        skill = LiftedSkill.model_validate(
            {"steps": [step], "parameters": [{"name": n, "quantity": "length"} for n in names]}
        )
        assert skill.steps[0].controllers


def test_role_table_follows_the_pipeline():
    assert ROLES["task_decomposer"].schema is Decomposition
    assert ROLES["task_decomposer"].inputs == ("request", "observation")
    assert ROLES["skill_generator"].inputs == ("decomposition", "observation", "scene_facts")
    assert ROLES["parameter_setter"].stage == "parameters"
    assert "scene_facts" in ROLES["parameter_setter"].inputs
    assert all(spec.prompt_file.is_file() for spec in ROLES.values())


def test_the_image_is_the_observation_rgb_exactly():
    observation = observation_sample()
    observation.rgb[:] = (np.arange(observation.rgb.size) % 251).reshape(observation.rgb.shape)
    request = build_request("task_decomposer", AgentInputs(INSTRUCTION, observation))
    assert request.images()[0].png == observation_png(observation)
    assert prompting.scene_labels(observation) == ["ball", "basket", "table"]


def test_skill_generator_answers_are_checked_against_the_subtasks():
    request = build_request("skill_generator", inputs())
    wanted = [s.name for s in decomposition().subtasks]
    skill = lifted_skill_of(decomposition())
    assert [step.subtask for step in skill.steps] == wanted
    assert request.check is not None and request.check(skill) is None

    renamed = skill.model_copy(deep=True)
    renamed.steps[0].subtask = "reach_ball"
    problem = request.check(renamed)
    assert "steps that match no subtask: reach_ball" in problem
    assert f"subtasks with no step: {wanted[0]}" in problem

    swapped = skill.model_copy(deep=True)
    swapped.steps[0], swapped.steps[1] = swapped.steps[1], swapped.steps[0]
    assert "out of order" in request.check(swapped)
    assert build_request("parameter_setter", inputs()).check is None


def test_a_rendered_prompt_names_its_image_and_a_heuristic_posts_no_body():
    request = build_request("skill_generator", inputs())
    provider = HeuristicProvider("skill_generator", lambda _request: None)
    reply = prompting.render_prompt(request, provider, {"decomposition": 1, "observation": 1})
    (image,) = reply.images
    assert (image.width, image.height) == (64, 48)
    assert image.sha256 == sha256_hex(observation_png(inputs().observation))
    ((role, parts),) = reply.messages
    assert role == "user" and f"[image sha256:{image.sha256}]" in parts
    assert reply.system == request.system and reply.schema_name == "LiftedSkill"
    assert reply.provider == "heuristic" and reply.body is None


def test_the_answer_s_token_budget_grows_with_the_subtasks_and_the_placeholders():
    skill_request = build_request("skill_generator", inputs())
    assert skill_request.output_tokens == 500 + 400 * len(decomposition().subtasks)
    many = Decomposition(
        subtasks=[{"name": f"step_{i}", "description": "do it"} for i in range(30)]
    )
    more = dataclasses.replace(inputs(), decomposition=many)
    assert build_request("skill_generator", more).output_tokens == 12500
    setter = build_request("parameter_setter", inputs())
    assert setter.output_tokens == 300 + 80 * len(lifted_skill().parameters)
    assert build_request("task_decomposer", inputs()).output_tokens == 0


def test_the_skill_generator_and_the_parameter_setter_are_shown_the_scene_facts():
    with SimRobot() as robot:
        scene = render(robot, "ball_basket", seed=4)
    truth = scene.truth.ground_truth_keypoints()["ball_body_center"]
    observation = as_seen(scene.observation, 0.0)
    facts = measure_scene(SceneCloud(observation))
    measured = dataclasses.replace(inputs(), observation=observation, scene_facts=facts)
    for role in ("skill_generator", "parameter_setter"):
        user = "\n".join(
            part.text
            for part in build_request(role, measured).messages[0].parts
            if isinstance(part, TextPart)
        )
        (ball,) = re.findall(r"- ball: centre \(([-\d.]+), ([-\d.]+), ([-\d.]+)\) m", user)
        assert np.linalg.norm(np.array(ball, float) - truth) < 0.015, role
        assert "- basket: centre (" in user and "- table" not in user
    decomposer = build_request("task_decomposer", measured).messages[0].parts[0].text
    assert "- ball: centre" not in decomposer  # it works while the scene is measured
    unmeasured = build_request("skill_generator", inputs()).messages[0].parts[0].text
    assert "(no depth measurements with this request)" in unmeasured


def test_a_per_subtask_request_asks_one_step_after_those_written():
    first = lifted_skill_of(decomposition()).model_copy(deep=True)
    first.steps = first.steps[:1]
    first.parameters = [p for p in first.parameters if p.name in first.placeholders()]
    ask = dataclasses.replace(inputs(), subtask=1, written=first)
    request = build_request("skill_generator", ask)
    text = request.messages[0].parts[-1].text
    assert "Write only the step of subtask 2, grasp_ball:" in text
    assert "already written" in text and "1. approach_ball" in text
    assert request.output_tokens == 500 + 400
    second = lifted_skill_of(decomposition()).model_copy(deep=True)
    second.steps = second.steps[1:2]
    second.parameters = [p for p in second.parameters if p.name in second.placeholders()]
    assert request.check(second) is None
    assert "steps that match no subtask: approach_ball" in request.check(first)
    joined = prompting.append_steps(first, second)
    assert [s.subtask for s in joined.steps] == ["approach_ball", "grasp_ball"]
    assert len({p.name for p in joined.parameters}) == len(joined.parameters)


def test_a_per_subtask_answer_may_not_redeclare_a_placeholder_otherwise():
    first = lifted_skill_of(decomposition()).model_copy(deep=True)
    first.steps = first.steps[:1]
    name = first.placeholders()[0]
    first.parameters = [p for p in first.parameters if p.name == name]
    clash = first.model_copy(deep=True)
    clash.steps[0].subtask = "grasp_ball"
    clash.parameters[0].quantity = "time" if clash.parameters[0].quantity != "time" else "force"
    problem = prompting.conflicts(first, clash)
    assert f"${name} is declared as {clash.parameters[0].quantity}" in problem
    assert prompting.conflicts(first, first) is None


def test_the_measured_facts_say_which_object_is_held():
    with SimRobot() as robot:
        scene = render(robot, "iron_tie", seed=4)
    observation = as_seen(scene.observation, 0.0)
    facts = prompting.scene_facts(measure_scene(SceneCloud(observation)))
    (iron,) = [line for line in facts.splitlines() if line.startswith("- iron:")]
    (tie,) = [line for line in facts.splitlines() if line.startswith("- tie:")]
    assert "held in the gripper" in iron and "held" not in tie
    assert "above the surface it stands on" in tie
