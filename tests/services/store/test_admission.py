"""The store at the door: a submission is checked against what can be known when it arrives
(schema bounds, robots alive by liveliness, the robot's scene catalogue), and a run whose
robot vanishes later fails within the deadline with a stored reason."""

from __future__ import annotations

import pytest

from common.contracts.artifact import ErrorRecord, TaskRequest
from common.contracts.errors import RemoteError
from common.contracts.messages import SubmitReply
from common.runtime.store_client import StoreClient
from tests.support import samples
from tests.support.deployment import play_robot, wait_alive, wait_for


def test_what_can_be_known_at_submit_is_a_named_error_there(deployment, store):
    deployment.start("sim_robot", "--robot-id", "sim0")
    with deployment.bus() as bus:
        wait_alive(bus, "sim_robot", timeout_s=60)
        client = StoreClient(bus)
        # what a third-party client that never ran pydantic could put on the bus
        negative = TaskRequest.model_construct(**(samples.request().model_dump() | {"seed": -5}))
        with pytest.raises(RemoteError, match="seed") as refused:
            bus.request(bus.keys.task_submit(), negative, SubmitReply, timeout_s=10)
        assert refused.value.code == "schema"
        assert "greater than or equal to 0" in str(refused.value)

        with pytest.raises(RemoteError, match="robot 'sim9' is not alive") as absent:
            client.submit(TaskRequest(instruction="x", scene="ball_basket", robot_id="sim9"))
        assert absent.value.code == "unavailable" and "alive robots: sim0" in str(absent.value)

        with pytest.raises(RemoteError, match="robot sim0 has no scene 'ball_bsket'") as scene:
            client.submit(TaskRequest(instruction="x", scene="ball_bsket"))
        assert scene.value.code == "not_found" and "close_drawer" in str(scene.value)

        run_id = client.submit(TaskRequest(instruction="x", scene="ball_basket"))
        assert client.run(run_id).run.request.robot_id == "sim0"
        assert [r.run_id for r in client.runs().runs] == [run_id]  # nothing refused was stored


def test_a_run_whose_robot_vanishes_fails_within_the_deadline(deployment):
    deployment.extra_env["GTA2_STORE__ROBOT_ABSENT_DEADLINE_S"] = "1.0"
    deployment.start_alive("store")
    with deployment.bus("stays") as bus, deployment.bus("vanishes") as doomed:
        play_robot(bus, "sim0")
        play_robot(doomed, "sim1")
        client = StoreClient(bus)
        kept = client.submit(samples.request())
        lost = client.submit(samples.request().model_copy(update={"robot_id": "sim1"}))
        doomed.close()  # robot sim1's driver goes away: its token vanishes

        wait_for(lambda: client.run(lost).run.status == "error", 15, "the lost run to fail")
        [error] = client.run(lost).errors
        assert error.stage == "observation" and error.code == "unavailable" and error.retryable
        assert "robot sim1 has been gone for" in error.reason
        assert f"gta2 retry {lost} --stage observation" in error.hint
        assert client.run(kept).run.status == "running" and not client.run(kept).errors


def test_a_full_robot_queue_refuses_with_when_to_ask_again_and_drops_nothing(deployment):
    deployment.extra_env["GTA2_STORE__MAX_OPEN_RUNS_PER_ROBOT"] = "2"
    deployment.start_alive("store")
    with deployment.bus() as bus:
        play_robot(bus, "sim0")
        play_robot(bus, "sim1")
        client = StoreClient(bus)
        first, _second = (client.submit(samples.request()) for _ in range(2))
        with pytest.raises(RemoteError, match="robot sim0 has 2 runs queued") as full:
            client.submit(samples.request())
        assert full.value.code == "busy" and full.value.retryable
        assert full.value.retry_after_s is not None and full.value.retry_after_s > 0
        assert len(client.runs().runs) == 2  # refused, not stored
        [queue] = [q for q in client.queues().robots if q.robot_id == "sim0"]
        assert queue.open_runs == 2 and queue.oldest_wait_s is not None
        assert queue.oldest_wait_s >= 0 and queue.pace_s is None  # nothing evaluated yet
        other = client.submit(samples.request().model_copy(update={"robot_id": "sim1"}))
        client.commit_error(
            ErrorRecord(run_id=first, stage="observation", code="robot", reason="test: stopped")
        )  # a stopped run leaves the queue
        third = client.submit(samples.request())
        assert {r.run_id for r in client.runs().runs} >= {first, other, third}
