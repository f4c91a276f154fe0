"""Conformance: a model-written skill through the whole pipeline, over each provider's real SDK.

For each task of the suite, a skill written as a capable model would write it from the
prompts alone (``tests/support/conformance/<scene>.json``) is served by a local HTTP server
speaking one wire API (Anthropic Messages, OpenAI Chat Completions, Gemini
``generateContent``); the agents service asks it through the official SDK, and the skill
goes through grounding, compilation and execution in simulation, as separate processes on
the bus. The suite runs each task once, rotating the SDKs (the full tasks × SDKs grid is
``tests/benchmarks/bench_conformance.py``).
"""

from __future__ import annotations

import copy
import json
import re
from collections.abc import Iterator

import pytest

from common.contracts.messages import RunDetail
from common.contracts.skill import LiftedSkill
from common.lib.providers.images import sha256_hex
from common.runtime.client import Gta2Client
from services.agents.roles import ROLES
from tests.common.lib.providers.dialects import DIALECTS
from tests.support.scripted_model import (
    Cell,
    ScriptedModel,
    conformance_scenes,
    conformance_skill,
    finished_run,
    skill_for,
    started_cell,
)

pytestmark = pytest.mark.slow

CASES = sorted(
    ((scene, DIALECTS[i % len(DIALECTS)]) for i, scene in enumerate(conformance_scenes())),
    key=lambda case: DIALECTS.index(case[1]),
)
"""(scene, dialect): each scene once, the dialects in turn (grouped, so the agents service
restarts once per dialect)."""


@pytest.fixture(scope="module")
def cell(tmp_path_factory) -> Iterator[Cell]:
    with started_cell(tmp_path_factory.mktemp("conformance") / "data") as running:
        yield running


def assert_succeeded(client: Gta2Client, run_id: str, detail: RunDetail) -> None:
    assert detail.run.status == "completed", [e.summary() for e in detail.errors]
    outcome = client.store.read(run_id, "evaluation").content
    assert outcome.success, outcome.summary()


@pytest.mark.parametrize(
    "scene, dialect", CASES, ids=[f"{scene}-{dialect.name}" for scene, dialect in CASES]
)
def test_conformance_task_succeeds_through_the_sdk(cell, scene, dialect):
    model = cell.serve(dialect)
    model.queue_skill(conformance_skill(scene))
    with finished_run(cell, scene) as (client, run_id, detail):
        assert_succeeded(client, run_id, detail)
        for spec in ROLES.values():
            provenance = client.store.read(run_id, spec.stage).provenance
            assert (provenance.provider, provenance.model) == (dialect.name, dialect.model)
            assert provenance.calls, spec.stage
            for call in provenance.calls:
                assert call.tokens_in > 0 and call.tokens_out > 0, spec.stage
                assert call.latency_s > 0 and call.error is None, spec.stage
    assert model.pending() == {}


def test_conformance_schema_faults_are_reasked_and_the_run_succeeds(cell):
    """The first Skill Generator answer is cut-off JSON and the first Parameter Setter
    answer misses a placeholder's unit: each is re-asked with the problem, and the run ends
    as if the model had answered well at once."""
    skill = conformance_skill("close_drawer")
    model = cell.serve(CASES[-1][1])
    truncated = model.dialect.raw_text(json.dumps(skill["lifted_skill"])[:200])
    parameters = copy.deepcopy(skill["parameters"])
    del parameters["values"]["push_force"]["unit"]
    model.queue("decomposition", skill["decomposition"])
    model.queue("lifted_skill", truncated, skill["lifted_skill"])
    model.queue("parameters", parameters, skill["parameters"])
    with finished_run(cell, "close_drawer") as (client, run_id, detail):
        assert_succeeded(client, run_id, detail)
        lifted_calls = client.store.read(run_id, "lifted_skill").provenance.calls
        parameter_calls = client.store.read(run_id, "parameters").provenance.calls
    assert [c.error is None for c in lifted_calls] == [False, True]
    assert "malformed JSON" in lifted_calls[0].error
    assert [c.error is None for c in parameter_calls] == [False, True]
    assert "push_force.unit" in parameter_calls[0].error
    reasks = {f.stage: f for f in detail.feedback}  # each round is a feedback record
    assert set(reasks) == {"lifted_skill", "parameters"}
    assert all(f.origin == "repair" and f.inline for f in reasks.values())
    assert reasks["lifted_skill"].text == lifted_calls[0].reasked
    assert "malformed JSON" in reasks["lifted_skill"].text
    assert "push_force.unit" in reasks["parameters"].text
    shown = cell.deployment.cli("show", run_id)
    assert shown.returncode == 0, shown.stderr
    reask_line = f"<< lifted_skill repair {reasks['lifted_skill'].id}, re-asked inside its answer"
    assert f"{reask_line}: Your previous answer could not be used: malformed JSON" in shown.stdout
    assert model.pending() == {}


def with_keypoint(lifted: dict, old: str, new: str) -> dict:
    """``lifted`` with every mention of keypoint ``old`` renamed ``new``."""
    return json.loads(json.dumps(lifted).replace(old, new))


def test_conformance_grounding_error_goes_back_to_the_skill_generator(cell):
    """The Skill Generator first names steps that are not the subtasks (re-asked at once),
    then a part word the Vision Module rejects: grounding fails, its error goes back to the
    Skill Generator as repair feedback, and the revised skill runs to success."""
    skill = conformance_skill("close_drawer")
    model = cell.serve(CASES[0][1])
    renamed = copy.deepcopy(skill["lifted_skill"])
    renamed["steps"][1]["subtask"] = "push_it"
    knob = with_keypoint(skill["lifted_skill"], "drawer_front_center", "drawer_knob_center")
    model.queue("decomposition", skill["decomposition"])
    model.queue("lifted_skill", renamed, knob, skill["lifted_skill"])
    model.always("parameters", skill["parameters"])
    with finished_run(cell, "close_drawer") as (client, run_id, detail):
        assert_succeeded(client, run_id, detail)
        (reask,) = [f for f in detail.feedback if f.inline]
        (repair,) = [f for f in detail.feedback if not f.inline]
        first = client.store.read(run_id, "lifted_skill", repair_source(detail, "lifted_skill"))
    assert (repair.stage, repair.origin) == ("lifted_skill", "repair")
    assert "unknown part or location 'knob'" in repair.text
    assert (reask.stage, reask.origin) == ("lifted_skill", "repair")
    assert "steps that match no subtask: push_it" in reask.text
    assert [c.error is None for c in first.provenance.calls] == [False, True]
    assert "steps that match no subtask: push_it" in first.provenance.calls[0].error
    assert any(e.stage == "grounding" and e.cause == "lifted_skill" for e in detail.errors)
    asked = dialect_texts(model, "LiftedSkill")[-1]
    assert "unknown part or location 'knob'" in asked  # the model read the error
    assert model.pending() == {}


def test_conformance_compile_error_goes_back_to_the_parameter_setter(cell):
    """A push force over the envelope fails the compiler; the error goes back to the
    Parameter Setter alone (the skill is kept) and the revised values run to success."""
    skill = conformance_skill("close_drawer")
    model = cell.serve(CASES[0][1])
    forceful = copy.deepcopy(skill["parameters"])
    forceful["values"]["push_force"]["value"] = 80
    model.queue("decomposition", skill["decomposition"])
    model.queue("lifted_skill", skill["lifted_skill"])
    model.queue("parameters", forceful, skill["parameters"])
    with finished_run(cell, "close_drawer") as (client, run_id, detail):
        assert_succeeded(client, run_id, detail)
        versions = {h.stage: h.version for h in detail.artifacts}
    (repair,) = detail.feedback
    assert (repair.stage, repair.origin) == ("parameters", "repair")
    assert "exceeds max_force_n" in repair.text
    assert versions["lifted_skill"] == 1 and versions["decomposition"] == 1
    assert model.pending() == {}


def test_conformance_repairs_are_bounded_and_then_the_run_fails(cell):
    """A Skill Generator that keeps naming a part the Vision Module rejects gets
    agents.max_repairs (2) rounds of repair; then the run ends with the grounding error."""
    skill = conformance_skill("close_drawer")
    model = cell.serve(CASES[0][1])
    knob = with_keypoint(skill["lifted_skill"], "drawer_front_center", "drawer_knob_center")
    model.queue("decomposition", skill["decomposition"])
    model.always("lifted_skill", knob)
    model.always("parameters", skill["parameters"])
    with finished_run(cell, "close_drawer") as (_client, _run_id, detail):
        assert detail.run.status == "error"
    assert [(f.stage, f.origin) for f in detail.feedback] == [("lifted_skill", "repair")] * 2
    assert model.asked.count("LiftedSkill") == 3
    final = detail.errors[-1]
    assert final.stage == "grounding" and "knob" in final.reason


def repair_source(detail: RunDetail, stage: str) -> int:
    """The version of ``stage`` the run's first repair feedback was about."""
    return min(h.version for h in detail.artifacts if h.stage == stage)


def dialect_texts(model: ScriptedModel, schema: str) -> list[str]:
    """The text of every request for ``schema`` the model received, in order."""
    texts = []
    for received in model.api.received:
        if model.dialect.schema(received.body).get("title") == schema:
            turns = model.dialect.turns(received.body)
            texts.append("\n".join(t for turn in turns for t in model.dialect.texts(turn)))
    return texts


def test_gta2_prompt_prints_what_the_sdk_sent(cell):
    """``gta2 prompt ROLE RUN --body`` shows the request the agents service built for the
    role's provider: the same system text, schema and conversation the server received,
    with the image as its hash."""
    scene, dialect = CASES[0]
    model = cell.serve(dialect)
    model.queue_skill(conformance_skill(scene))
    with finished_run(cell, scene) as (client, run_id, detail):
        assert_succeeded(client, run_id, detail)
    shown = cell.deployment.cli("prompt", "skill_generator", run_id, "--body")
    assert shown.returncode == 0, shown.stderr
    text = shown.stdout
    assert text.startswith(f"skill_generator via {dialect.name} ({dialect.model}), from ")
    assert "=== output schema LiftedSkill (kind, steps, parameters)" in text
    (image,) = re.findall(r"\[image sha256:([0-9a-f]{64})\] 640×480 px", text)
    printed = json.loads(text.split("=== request body\n", 1)[1])
    (received,) = [
        r.body for r in model.api.received if dialect.schema(r.body).get("title") == "LiftedSkill"
    ]
    assert dialect.system_text(printed) == dialect.system_text(received)
    assert dialect.schema(printed) == dialect.schema(received)
    assert dialect.texts(dialect.turns(printed)[0]) == dialect.texts(dialect.turns(received)[0])
    assert image in json.dumps(printed) and image not in json.dumps(received)
    assert sha256_hex(dialect.images(dialect.turns(received)[0])[0]) == image


@pytest.mark.parametrize(
    ("labels", "scene"),
    [
        ("ball, basket, robot, table", "ball_basket"),
        ("ball, basket, robot, table, wall", "ball_basket_obstacle"),
    ],
)
def test_the_conformance_server_tells_the_scene_from_the_request(labels, scene):
    text = (
        'Instruction: "Put the ball into the basket"\n\n'
        f"Objects the camera's segmentation reports: {labels}.\n"
    )
    assert skill_for(text) == conformance_skill(scene)
    assert skill_for("no instruction here") is None


def test_conformance_skill_generator_asked_one_subtask_at_a_time(cell):
    """With ``agents.skill_generator_requests = per_subtask`` the Skill Generator is asked
    once per subtask, each request showing the steps already written; the joined skill is the
    whole one and runs to success."""
    scene, dialect = CASES[-1]
    skill = conformance_skill(scene)
    model = cell.serve(dialect, GTA2_AGENTS__SKILL_GENERATOR_REQUESTS="per_subtask")
    model.queue("decomposition", skill["decomposition"])
    model.always("lifted_skill", skill["lifted_skill"])
    model.queue("parameters", skill["parameters"])
    with finished_run(cell, scene) as (client, run_id, detail):
        assert_succeeded(client, run_id, detail)
        joined = client.store.read(run_id, "lifted_skill")
    steps = len(skill["decomposition"]["subtasks"])
    assert model.asked.count("LiftedSkill") == len(joined.provenance.calls) == steps
    whole = LiftedSkill.model_validate(skill["lifted_skill"])
    assert joined.content.steps == whole.steps
    assert {p.name for p in joined.content.parameters} == {p.name for p in whole.parameters}
    asked = dialect_texts(model, "LiftedSkill")
    assert f"Write only the step of subtask {steps}, " in asked[-1]
    assert "already written" in asked[-1] and "already written" not in asked[0]


def test_conformance_mixed_roles_agree_on_placeholder_names(cell):
    """A language-model Skill Generator beside the rule-based Parameter Setter is told the
    names that setter knows; a name it has no rule for goes back to the Skill Generator as
    repair feedback, and the renamed skill runs to success with the rules' values."""
    scene, dialect = CASES[0]
    skill = conformance_skill(scene)
    model = cell.serve(dialect, GTA2_AGENTS__PARAMETER_SETTER__PROVIDER="heuristic")
    unknown = json.loads(json.dumps(skill["lifted_skill"]).replace("carry_height", "carry_gap"))
    model.queue("decomposition", skill["decomposition"])
    model.queue("lifted_skill", unknown, skill["lifted_skill"])
    with finished_run(cell, scene) as (client, run_id, detail):
        assert_succeeded(client, run_id, detail)
        parameters = client.store.read(run_id, "parameters")
    (repair,) = detail.feedback
    assert (repair.stage, repair.origin) == ("lifted_skill", "repair")
    assert "no rule for placeholder(s) $carry_gap" in repair.text
    assert parameters.provenance.provider == "heuristic"
    assert "ParameterAssignment" not in model.asked
    first_request = dialect_texts(model, "LiftedSkill")[0]
    assert "The Parameter Setter sets values by the placeholder's name" in first_request
    assert "`approach_offset`" in first_request
