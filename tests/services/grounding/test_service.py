"""The grounding service as a separate process over real Zenoh with the real store: it
grounds the run's observation, applies feedback, and stores errors that name the problem."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.artifact import Feedback, TaskRequest
from common.contracts.messages import Empty, Health
from common.contracts.skill import Decomposition, Subtask
from common.runtime.store_client import StoreClient
from tests.services.grounding.helpers import skill_for
from tests.support.deployment import play_robot, wait_alive, wait_for
from tests.support.samples import artifact_commit

FEATURES = ["ball_body_center", "basket_rim_center", "along(eef_tcp,ball_body_center)"]


def commit(store, run_id, stage, inputs, content):
    return store.commit(artifact_commit(run_id, stage, inputs, content))


def start_run(store, observation, features) -> str:
    run_id = store.submit(
        TaskRequest(instruction="Put the ball into the basket", scene="ball_basket")
    )
    commit(store, run_id, "observation", {"request": 1}, observation)
    decomposition = Decomposition(subtasks=[Subtask(name="ground", description="test")])
    commit(store, run_id, "decomposition", {"request": 1, "observation": 1}, decomposition)
    commit(
        store, run_id, "lifted_skill", {"decomposition": 1, "observation": 1}, skill_for(features)
    )
    return run_id


def grounding_version(store, run_id, version):
    headers = store.headers(run_id, "grounding")
    return headers[-1] if headers and headers[-1].version >= version else None


@pytest.fixture
def services(deployment):
    deployment.start("store")
    deployment.start("grounding")
    with deployment.bus() as bus:
        play_robot(bus)
        wait_alive(bus, "store")
        wait_alive(bus, "grounding", timeout_s=60)
        yield bus


@pytest.mark.slow
def test_service_grounds_edits_and_reports_errors(services, renders):
    rendered = renders.get("ball_basket", 0)
    store = StoreClient(services)
    health = services.request(services.keys.health("grounding"), Empty(), Health)
    assert health.detail["backend"] == "geometric"

    run_id = start_run(store, rendered.observation, FEATURES)
    header = wait_for(lambda: grounding_version(store, run_id, 1), 60, "grounding v1")
    assert header.inputs == {"lifted_skill": 1, "observation": 1}
    assert header.provenance.provider == "geometric"
    grounding = store.read(run_id, "grounding").content
    for name in ("ball_body_center", "basket_rim_center"):
        error = np.linalg.norm(
            np.array(grounding.keypoints[name].position) - rendered.keypoints[name]
        )
        assert error < 0.015
    assert "along(eef_tcp,ball_body_center)" in grounding.axes

    store.feedback(
        Feedback(run_id=run_id, stage="grounding", edit={"basket_rim_center": "0.5,-0.15,0.09"})
    )
    wait_for(lambda: grounding_version(store, run_id, 2), 30, "grounding v2 (edit)")
    edited = store.read(run_id, "grounding").content
    assert edited.keypoints["basket_rim_center"].position == (0.5, -0.15, 0.09)
    assert edited.keypoints["ball_body_center"] == grounding.keypoints["ball_body_center"]

    store.feedback(
        Feedback(run_id=run_id, stage="grounding", text="ball_body_center is 1 cm higher")
    )
    wait_for(lambda: grounding_version(store, run_id, 3), 30, "grounding v3 (text)")
    shifted = store.read(run_id, "grounding").content
    delta = np.array(shifted.keypoints["ball_body_center"].position) - np.array(
        grounding.keypoints["ball_body_center"].position
    )
    assert delta == pytest.approx([0, 0, 0.01])
    assert shifted.keypoints["basket_rim_center"].position == (0.5, -0.15, 0.09)

    bad = start_run(store, rendered.observation, ["mug_handle_center"])
    errors = wait_for(lambda: store.run(bad).errors, 30, "error record of the bad run")
    (record,) = errors
    assert record.stage == "grounding" and record.code == "grounding"
    assert "mug_handle_center" in record.reason and "visible: ball, basket, table" in record.reason
