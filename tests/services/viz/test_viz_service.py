"""The viz as a process beside a real store: recordings follow commits, and a viz killed with
kill -9 catches up from the store when it comes back."""

from __future__ import annotations

import signal
import subprocess
from pathlib import Path

import pytest

from clients import viewer as view
from common.contracts.artifact import ErrorRecord
from common.contracts.messages import Empty, Health, TelemetryBatch
from common.runtime.recordings import recording_path
from common.runtime.store_client import StoreClient
from services.viz import entities as ent
from tests.services.viz.builders import ball_grounding, execution, rows_of, table_observation
from tests.services.viz.readback import p, read
from tests.support import samples
from tests.support.deployment import free_port, listening, play_robot, wait_alive, wait_for

FAST = {"GTA2_VIZ__DEBOUNCE_S": "0.1", "GTA2_VIZ__MAX_DELAY_S": "0.5"}


def start_viz(deployment):
    return deployment.start_alive("viz", env=FAST)


def holds(path, *entities):
    """The recording at ``path`` exists and holds every entity."""
    if not path.exists():
        return False
    found = read(path).entities
    return all(p(e) in found for e in entities)


def test_recording_follows_the_store_and_catches_up_after_kill(deployment, store):
    directory = deployment.settings().recordings_dir
    viz = start_viz(deployment)
    with deployment.bus() as bus:
        play_robot(bus)
        client = StoreClient(bus)
        run_id = client.submit(samples.request())
        path = recording_path(directory, run_id)
        samples.committed(client, run_id, "observation", table_observation())
        samples.committed(client, run_id, "decomposition", samples.decomposition())
        wait_for(
            lambda: holds(path, ent.RGB, ent.POINTS, ent.stage_document("decomposition", 1)),
            30,
            "the recording with the observation and the decomposition",
        )
        health = bus.request(bus.keys.health("viz"), Empty(), Health)
        assert health.detail["recordings"] == str(directory)

        viz.kill(signal.SIGKILL)
        samples.committed(client, run_id, "scene_facts", samples.scene_facts_sample())
        samples.committed(client, run_id, "lifted_skill", samples.lifted_skill())
        samples.committed(client, run_id, "grounding", ball_grounding())
        client.commit_error(
            ErrorRecord(
                run_id=run_id, stage="parameters", code="agent", reason="no value for $hover_height"
            )
        )
        assert not holds(path, ent.stage_document("lifted_skill", 1))  # nobody wrote it

        second = client.submit(samples.request())  # a run the viz never heard of
        start_viz(deployment)
        wait_for(
            lambda: holds(
                path,
                ent.stage_document("lifted_skill", 1),
                ent.keypoint("ball_body_center"),
                ent.image_keypoint("ball_body_center"),
                ent.stage_errors("parameters"),
            ),
            30,
            "the caught-up recording",
        )
        wait_for(
            lambda: holds(recording_path(directory, second), ent.stage_document("request", 1)),
            30,
            "the second run's recording",
        )
    back = read(path)
    assert back.recording_id == run_id and back.blueprints == 1
    assert "no value for $hover_height" in back.text(p(ent.stage_errors("parameters")))


def test_a_viz_started_before_the_store_catches_up_once_it_answers(deployment, store):
    with deployment.bus() as bus:
        play_robot(bus)
        client = StoreClient(bus)
        run_id = client.submit(samples.request())
        samples.committed(client, run_id, "observation", table_observation())
    assert store.stop() == 0
    start_viz(deployment)  # its first catch-up finds no store
    deployment.start("store")
    path = recording_path(deployment.settings().recordings_dir, run_id)
    wait_for(
        lambda: holds(path, ent.RGB, ent.stage_document("observation", 1)),
        60,
        "the recording written by a retried catch-up",
    )


@pytest.fixture
def live_viewer(tmp_path):
    """A headless rerun viewer server on loopback that saves what it receives."""
    port, saved = free_port(), tmp_path / "live.rrd"
    command = [
        str(view.rerun_binary()),
        "--bind",
        "127.0.0.1",
        "--port",
        str(port),
        "--save",
        str(saved),
    ]
    server = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_for(lambda: listening(port), 30, "the rerun server")
        yield view.grpc_url(port), server, saved
    finally:
        if server.poll() is None:
            server.kill()
            server.wait(timeout=10)


def _holds_rows(saved: Path, entity: str, n: int) -> bool:
    """True once the saved live stream holds ``n`` temporal rows of ``entity``."""
    try:
        return read(saved).rows(entity, static=False) >= n
    except Exception:  # not written yet, or its last chunk still being written
        return False


@pytest.mark.filterwarnings("ignore:RRD file has no footer")  # a live save has no footer
def test_live_stream_carries_records_and_telemetry_once(deployment, store, live_viewer):
    url, server, saved = live_viewer
    viz = deployment.start("viz", env=FAST | {"GTA2_VIZ__STREAM_TO": url})
    n = 40
    with deployment.bus() as bus:
        play_robot(bus)
        wait_alive(bus, "viz")
        client = StoreClient(bus)
        run_id = client.submit(samples.request())
        samples.committed(client, run_id, "observation", table_observation())

        def health() -> Health:
            return bus.request(bus.keys.health("viz"), Empty(), Health)

        wait_for(lambda: int(health().detail["live_sent"]) >= 1, 30, "the first live update")
        full = samples.trajectory(n)
        for start in (0, 10):  # the first half of the execution, live
            bus.put(
                bus.keys.run_telemetry(run_id),
                TelemetryBatch(
                    run_id=run_id,
                    attempt=1,
                    step_names=["approach", "grasp"],
                    samples=rows_of(full, start, start + 10),
                ),
            )
        wait_for(lambda: int(health().detail["live_sent"]) >= 3, 30, "the telemetry sent")
        samples.committed(client, run_id, "execution", execution(n), inputs={})
        path = recording_path(deployment.settings().recordings_dir, run_id)
        wait_for(lambda: holds(path, ent.stage_document("execution", 1)), 30, "the recording")
        wait_for(
            lambda: health().queue_depth == 0 and int(health().detail["live_sent"]) >= 4,
            30,
            "the execution sent live",
        )
        assert health().detail["live_dropped"] == "0"
    assert viz.stop() == 0  # a clean stop flushes the live streams
    # The server streams what it receives to its file: wait until the file holds the whole
    # telemetry, then stop the server (which then only closes the file) and read it whole.
    force = p(f"{ent.FORCE_MEASURED}/x")
    wait_for(lambda: _holds_rows(saved, force, n), 120, "the live stream saved by the server")
    server.send_signal(signal.SIGINT)
    wait_for(lambda: server.poll() is not None, 120, "the rerun server to exit")
    back = read(saved)
    assert back.recording_id == run_id
    for entity in (ent.RGB, ent.POINTS, ent.stage_document("execution", 1), ent.TCP):
        assert p(entity) in back.entities, entity
    assert back.rows(p(f"{ent.FORCE_MEASURED}/x"), static=False) == n  # telemetry + rest, once
    # the arm too: its poses once each, and its shape once, at the first live slice
    assert back.rows(p(f"{ent.ARM}/wrist_3_geom"), static=False) == n + 1
