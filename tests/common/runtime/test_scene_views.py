"""Scene views: one stored observation read and built once per process, shared by whoever
asks; a build that fails is tried again. Real store process, real bus."""

from __future__ import annotations

import threading

import pytest

from common.contracts.errors import RemoteError
from common.lib.perception.glyphs import templates
from common.runtime.scene_views import Once, SceneViews
from common.runtime.store_client import StoreClient
from tests.support import samples
from tests.support.deployment import play_robot, wait_for


def test_once_builds_for_the_first_caller_and_shares_with_the_waiting_ones():
    calls, release = [], threading.Event()

    def build() -> object:
        calls.append(1)
        release.wait(5.0)
        return object()

    once = Once(build)
    results: list[object] = []
    threads = [threading.Thread(target=lambda: results.append(once.value())) for _ in range(4)]
    for thread in threads:
        thread.start()
    release.set()
    for thread in threads:
        thread.join(5.0)
    assert len(calls) == 1 and len(results) == 4 and len({id(r) for r in results}) == 1


def test_once_does_not_keep_a_failure():
    attempts = []

    def build() -> int:
        attempts.append(1)
        if len(attempts) == 1:
            raise RuntimeError("store restarting")
        return 7

    once = Once(build)
    with pytest.raises(RuntimeError):
        once.value()
    assert once.value() == 7 and once.value() == 7 and len(attempts) == 2


def test_a_stored_observation_is_read_once_and_its_view_shared(deployment, store):
    with deployment.bus("views") as bus:
        play_robot(bus)
        client = StoreClient(bus)
        run_id = client.submit(samples.request())
        client.commit(
            samples.artifact_commit(
                run_id, "observation", {"request": 1}, samples.observation_sample()
            )
        )
        views = SceneViews(client, size=2)
        views.prefetch(run_id, 1)
        first = views.get(run_id, 1)
        assert views.get(run_id, 1) is first
        assert first.cloud.observation is first.observation
        assert first.cloud.points.shape == (*first.observation.depth_m.shape, 3)
        with pytest.raises(RemoteError, match="no observation v2"):
            views.get(run_id, 2)  # a version that does not exist is an error, not a hang


def test_warming_builds_the_letter_templates_before_any_view(deployment, store):
    templates.cache_clear()
    with deployment.bus("views") as bus:
        SceneViews(StoreClient(bus), size=1).warm()
        wait_for(lambda: templates.cache_info().currsize == 1, 30, "the letter templates")
