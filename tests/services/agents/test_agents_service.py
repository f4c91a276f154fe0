"""The agents service as a real process with a real store over Zenoh on loopback."""

from __future__ import annotations

import pytest

from common.contracts.artifact import Feedback, TaskRequest
from common.contracts.messages import Empty, Health
from common.lib.perception.pointcloud import SceneCloud
from common.lib.perception.scene_measure import measure_scene
from common.runtime.scene_views import as_seen
from common.runtime.store_client import StoreClient
from services.sim_robot.sim import SimRobot
from tests.services.agents.scenes import render
from tests.support import samples
from tests.support.deployment import play_robot, wait_alive, wait_for

INSTRUCTION = "Put the ball into the basket"


@pytest.fixture(scope="module")
def observation():
    with SimRobot() as robot:
        return render(robot, "ball_basket", 0).observation


def versions(client: StoreClient, run_id: str) -> dict[str, list[int]]:
    found: dict[str, list[int]] = {}
    for header in client.run(run_id).artifacts:
        found.setdefault(header.stage, []).append(header.version)
    return found


def start_run(client: StoreClient, observation) -> str:
    """A run with its observation and the scene facts the Vision Module measures of it."""
    run_id = client.submit(TaskRequest(instruction=INSTRUCTION, scene="ball_basket", seed=0))
    client.commit(samples.artifact_commit(run_id, "observation", {"request": 1}, observation))
    facts = measure_scene(SceneCloud(as_seen(observation, 0.0)))
    client.commit(samples.artifact_commit(run_id, "scene_facts", {"observation": 1}, facts))
    return run_id


def has(client, run_id, stage, version):
    return version in versions(client, run_id).get(stage, [])


def test_roles_produce_their_stages_and_feedback_revises_only_its_stage(deployment, observation):
    deployment.start("store")
    agents = deployment.start("agents")
    with deployment.bus() as bus:
        play_robot(bus)
        wait_alive(bus, "store")
        wait_alive(bus, "agents", timeout_s=60)
        client = StoreClient(bus)
        run_id = start_run(client, observation)
        wait_for(lambda: has(client, run_id, "parameters", 1), 60, "parameters v1", 0.2)
        assert versions(client, run_id) == {
            "request": [1],
            "observation": [1],
            "scene_facts": [1],
            "decomposition": [1],
            "lifted_skill": [1],
            "parameters": [1],
        }
        first = client.read(run_id, "parameters", 1)
        assert first.inputs == {"lifted_skill": 1, "observation": 1, "scene_facts": 1}
        assert first.provenance.provider == "heuristic"
        assert first.provenance.calls and first.provenance.calls[0].role == "parameter_setter"

        client.feedback(Feedback(run_id=run_id, stage="parameters", text="lift it higher"))
        wait_for(lambda: has(client, run_id, "parameters", 2), 60, "parameters v2", 0.2)
        second = client.read(run_id, "parameters", 2)
        assert second.feedback_id is not None
        before, after = first.content.values, second.content.values
        changed = {n for n in before if before[n].value != after[n].value}
        assert changed == {"lift_height"}
        assert after["lift_height"].value == pytest.approx(before["lift_height"].value + 0.03)

        client.feedback(
            Feedback(run_id=run_id, stage="parameters", edit={"retreat_height": "20 cm"})
        )
        wait_for(lambda: has(client, run_id, "parameters", 3), 60, "parameters v3", 0.2)
        third = client.read(run_id, "parameters", 3)
        assert third.provenance.provider == "edit" and not third.provenance.calls
        assert third.content.values["retreat_height"].value == 20
        assert third.content.values["lift_height"] == after["lift_height"]

        client.feedback(Feedback(run_id=run_id, stage="lifted_skill", retry=True))
        wait_for(lambda: has(client, run_id, "parameters", 4), 60, "parameters after retry", 0.2)
        stages = versions(client, run_id)
        assert stages["decomposition"] == [1]  # nothing upstream is regenerated
        assert stages["lifted_skill"] == [1, 2]
        assert client.read(run_id, "parameters", 4).inputs["lifted_skill"] == 2
        health = bus.request(bus.keys.health("agents"), Empty(), Health)
        assert set(health.roles) == {"task_decomposer", "skill_generator", "parameter_setter"}
    assert agents.alive(), agents.log()


def test_work_committed_while_down_is_caught_up_and_bad_instructions_are_errors(
    deployment, observation
):
    deployment.start("store")
    with deployment.bus() as bus:
        play_robot(bus)
        wait_alive(bus, "store")
        client = StoreClient(bus)
        good = start_run(client, observation)  # committed before the agents run
        bad = client.submit(TaskRequest(instruction="Sing a song", scene="ball_basket"))
        client.commit(samples.artifact_commit(bad, "observation", {"request": 1}, observation))
        deployment.start("agents", "--roles", "task_decomposer")
        wait_for(lambda: has(client, good, "decomposition", 1), 60, "caught-up decomposition", 0.2)
        errors = wait_for(lambda: client.run(bad).errors, 60, "an error record", 0.2)
        assert errors[0].stage == "decomposition" and errors[0].code == "agent"
        assert "place" in errors[0].reason and "ANTHROPIC_API_KEY" in errors[0].hint
        assert "lifted_skill" not in versions(client, good)  # that role is not hosted here


def test_one_role_switched_by_environment_leaves_the_others(deployment):
    deployment.start("store")
    env = {
        "GTA2_AGENTS__SKILL_GENERATOR__PROVIDER": "openai",
        "GTA2_AGENTS__SKILL_GENERATOR__MODEL": "qwen2.5-vl",
        "GTA2_AGENTS__SKILL_GENERATOR__BASE_URL": "http://127.0.0.1:9/v1",
        "OPENAI_API_KEY": "none",
    }
    deployment.start("agents", env=env)
    with deployment.bus() as bus:
        wait_alive(bus, "agents", timeout_s=60)
        roles = bus.request(bus.keys.health("agents"), Empty(), Health).roles
    assert (roles["skill_generator"].provider, roles["skill_generator"].model) == (
        "openai",
        "qwen2.5-vl",
    )
    assert roles["task_decomposer"].provider == "heuristic"
    assert roles["parameter_setter"].provider == "heuristic"


def test_a_subset_of_roles_and_a_bad_role_name(deployment):
    deployment.start("store")
    good = deployment.start("agents", "--roles", "parameter_setter", name="agents-ps")
    bad = deployment.start("agents", "--roles", "planner", name="agents-bad")
    with deployment.bus() as bus:
        wait_alive(bus, "agents", timeout_s=60)
        roles = bus.request(bus.keys.health("agents"), Empty(), Health).roles
    assert set(roles) == {"parameter_setter"}
    assert bad.popen.wait(timeout=60) == 2
    assert "unknown role(s) planner" in bad.log()
    assert good.alive()
