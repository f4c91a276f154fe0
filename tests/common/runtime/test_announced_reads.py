"""An input the store announced whole is read from memory: a stage worker keeps it, and its
read needs no round trip (checked with the store stopped). Real store process, real bus."""

from __future__ import annotations

import threading

from common.contracts.messages import ArtifactAnnouncement
from common.runtime.output import StageOutput
from common.runtime.stage_worker import StageWorker
from common.runtime.store_client import StoreClient
from tests.support import samples
from tests.support.deployment import play_robot, wait_for


def test_an_announced_input_is_read_without_the_store(deployment):
    store = deployment.start_alive("store")
    with deployment.bus("reader") as bus:
        play_robot(bus)
        client = StoreClient(bus, patience_s=1.0, timeout_s=1.0)
        worker = StageWorker(
            stage="lifted_skill",
            bus=bus,
            store=client,
            process=lambda _item: StageOutput(content=samples.lifted_skill()),
            producer="test/skills",
        )
        announced = threading.Event()

        def on_announcement(announcement: ArtifactAnnouncement, key: str) -> None:
            if announcement.header.stage == "decomposition":
                worker.on_announcement(announcement, key)
                announced.set()

        bus.subscribe(bus.keys.run_stages(), on_announcement, ArtifactAnnouncement)
        run_id = client.submit(samples.request())
        samples.committed(client, run_id, "observation", samples.observation_sample())
        samples.committed(client, run_id, "decomposition", samples.decomposition())
        wait_for(announced.is_set, 10, "the decomposition's announcement")
        store.stop()
        assert client.read(run_id, "decomposition", 1).content == samples.decomposition()
