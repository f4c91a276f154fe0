"""A robot executes its runs in submission order: the store holds a run's first execution
back while an earlier run of the same robot has neither executed nor failed, and a real stage
worker over Zenoh is woken when that run is done."""

from __future__ import annotations

import threading

from common.contracts.artifact import ErrorRecord
from common.contracts.errors import ValidationFailedError
from common.contracts.messages import ArtifactAnnouncement, WorkItem
from common.runtime.output import StageOutput
from common.runtime.stage_worker import StageWorker
from common.runtime.store_client import StoreClient
from tests.support import samples
from tests.support.deployment import play_robot, wait_for


def ready_to_execute(client: StoreClient, run_id: str) -> None:
    for stage, content in samples.chain("program"):
        samples.committed(client, run_id, stage, content)


def test_a_later_run_waits_for_the_earlier_one_and_is_named_as_waiting(deployment, store):
    with deployment.bus() as bus:
        play_robot(bus)
        client = StoreClient(bus)
        first, second = (client.submit(samples.request()) for _ in range(2))
        ready_to_execute(client, second)
        held = client.pending_work("execution", robot_id="sim0")
        assert held.items == [] and held.waiting == {second: first}
        ready_to_execute(client, first)
        assert [i.run_id for i in client.pending("execution", robot_id="sim0")] == [first]
        samples.committed(client, first, "execution", samples.all_samples()["Execution"])
        assert [i.run_id for i in client.pending("execution", robot_id="sim0")] == [second]


def test_a_worker_executes_in_submission_order_and_a_failed_run_releases_the_next(
    deployment, store
):
    with deployment.bus() as bus:
        play_robot(bus)
        client = StoreClient(bus)
        runs = [client.submit(samples.request()) for _ in range(3)]
        order: list[str] = []
        done = threading.Event()

        def execute(item: WorkItem) -> StageOutput:
            order.append(item.run_id)
            if len(order) == len(runs):
                done.set()
            if item.run_id == runs[0]:
                raise ValidationFailedError("the first run's program is refused")
            return StageOutput(content=samples.all_samples()["Execution"])

        worker = StageWorker(
            stage="execution", bus=bus, store=client, process=execute, producer="test/executor"
        )
        bus.subscribe(bus.keys.run_stages(), worker.on_announcement, ArtifactAnnouncement)
        bus.subscribe(bus.keys.run_errors(), worker.on_error, ErrorRecord)
        worker.start()
        try:
            for run_id in reversed(runs):  # the programs are ready last run first
                ready_to_execute(client, run_id)
            wait_for(done.is_set, 30, "three executions")
        finally:
            worker.stop()
        assert order == runs
        assert client.run(runs[0]).errors[0].code == "invalid"
        executed = [[h.stage for h in client.run(r).artifacts].count("execution") for r in runs]
        assert executed == [0, 1, 1]
