"""Faults, scripted and bounded: kill -9 of each service in turn mid-run (the router
included) under the supervisor, and a provider that hangs. Each run ends completed or
failed with a stored reason, and every artifact acknowledged before the fault is still
there, at the same version, afterwards. (Grounding and the executor are killed mid-run by
``test_pipeline.py``.) The store killed between a commit and its announcement is made
exactly: the row written to its database while it is down."""

from __future__ import annotations

import os
import signal
import socket

import pytest

from common.contracts.artifact import TaskRequest
from common.runtime.client import Gta2Client
from services.store.db import StoreDB
from services.store.engines import SqliteEngine
from tests.e2e.conftest import supervised
from tests.support import samples
from tests.support.deployment import Deployment, play_robot, service_pid, wait_alive, wait_for

pytestmark = pytest.mark.slow

KILLED = ("store", "agents", "compiler", "sim_robot", "viz", "router")


@pytest.fixture(scope="module")
def deployed(tmp_path_factory):
    """``gta2 up`` on a private port, prefix and data dir."""
    deployment = Deployment(data_dir=tmp_path_factory.mktemp("faults") / "data")
    with supervised(deployment):
        yield deployment


@pytest.mark.parametrize("service", KILLED)
def test_a_service_killed_mid_run_loses_nothing_acknowledged(deployed, service):
    with deployed.bus() as bus:
        client = Gta2Client(bus)
        run_id = client.submit(
            TaskRequest(instruction="Put the ball into the basket", scene="ball_basket", seed=21)
        )
        wait_for(lambda: "observation" in client.latest(run_id), 120, "the observation")
        victim = service_pid(bus, service)
        acknowledged = {(h.stage, h.version) for h in client.store.run(run_id).artifacts}
        os.kill(victim, signal.SIGKILL)
        wait_for(lambda: service_pid(bus, service) != victim, 120, f"{service} to be restarted")
        detail = client.wait(run_id, timeout_s=600)
        assert detail.run.status == "completed" or (
            detail.run.status == "error" and all(e.reason for e in detail.errors)
        ), detail
        after = {(h.stage, h.version) for h in client.store.run(run_id).artifacts}
        assert acknowledged <= after
        for stage, version in acknowledged:
            assert client.store.read(run_id, stage, version).version == version


def test_a_provider_that_hangs_fails_its_stage_with_a_stored_reason(deployment, store):
    with socket.socket() as silent:  # accepts connections (the kernel's backlog), never answers
        silent.bind(("127.0.0.1", 0))
        silent.listen(16)
        port = silent.getsockname()[1]
        deployment.start(
            "agents",
            env={
                "GTA2_AGENTS__TASK_DECOMPOSER__PROVIDER": "anthropic",
                "GTA2_AGENTS__TASK_DECOMPOSER__MODEL": "claude-test",
                "GTA2_AGENTS__TASK_DECOMPOSER__BASE_URL": f"http://127.0.0.1:{port}",
                "GTA2_AGENTS__TASK_DECOMPOSER__TIMEOUT_S": "1.5",
                "GTA2_AGENTS__TASK_DECOMPOSER__MAX_RETRIES": "1",
                "ANTHROPIC_API_KEY": "sk-test-key",
            },
        )
        with deployment.bus() as bus:
            play_robot(bus)
            wait_alive(bus, "agents", timeout_s=60)
            client = Gta2Client(bus)
            run_id = client.submit(samples.request())
            for stage, content in samples.chain("scene_facts"):  # the robot's and the vision's
                samples.committed(client.store, run_id, stage, content)
            detail = client.wait(run_id, timeout_s=120)
            assert detail.run.status == "error"
            [error] = [e for e in detail.errors if e.stage == "decomposition"]
            assert error.code == "provider" and "tim" in error.reason.lower(), error
            assert service_pid(bus, "agents")  # the agents service still answers


def test_an_artifact_committed_but_never_announced_is_taken_up_when_the_store_returns(
    deployment,
):
    """The store killed between a commit and its announcement: the row is in the database
    and nobody was told. Made here exactly — the store stopped, the row written to its file —
    and the compiler, which never heard of the grounding, compiles when the store is back
    (its workers catch up whenever a store comes into view)."""
    store = deployment.start_alive("store")
    deployment.start_alive("compiler")
    with deployment.bus() as bus:
        play_robot(bus)
        client = Gta2Client(bus)
        unannounced, announced = (client.submit(samples.request()) for _ in range(2))
        inputs = samples.chain("grounding")
        for run_id, stages in ((unannounced, inputs[:-1]), (announced, inputs)):
            for stage, content in stages:
                samples.committed(client.store, run_id, stage, content)
        # the compiler takes its wake-ups in order: once the second run is compiled, the
        # first run's are answered, and nothing is left to tell it of a grounding
        wait_for(lambda: compiled(client, announced), 60, "the second run's program")
        store.stop()
        stage, content = inputs[-1]
        database = StoreDB(SqliteEngine(deployment.data_dir / "store.sqlite3"))
        try:
            database.commit(
                samples.artifact_commit(
                    unannounced, stage, {"lifted_skill": 1, "observation": 1}, content
                )
            )
        finally:
            database.close()
        deployment.start_alive("store")
        wait_for(lambda: compiled(client, unannounced), 60, "the unannounced grounding taken up")


def compiled(client: Gta2Client, run_id: str) -> bool:
    """Whether the compiler has answered the run: a program or a stored error."""
    detail = client.store.run(run_id)
    return any(h.stage == "program" for h in detail.artifacts) or any(
        e.stage == "program" for e in detail.errors
    )
