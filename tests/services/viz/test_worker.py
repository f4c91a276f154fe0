"""The debounced rewrite worker: bursts become one rewrite, failures are retried."""

from __future__ import annotations

import threading

from common.contracts.errors import PeerUnavailableError, RemoteError
from services.viz.worker import RunWorker
from tests.support.deployment import wait_for


def test_a_burst_is_written_once_quiet_or_after_the_longest_delay():
    worker = RunWorker(lambda _run: None, quiet_s=0.3, max_delay_s=2.0, clock=lambda: 0.0)
    for at in (0.0, 0.1, 0.2):
        worker.mark("a", at=at)
    worker.mark("b", at=0.1)
    assert worker.due(0.45) == (["b"], 0.5)  # a's last mark was at 0.2
    assert worker.due(0.5) == (["a", "b"], None)
    for at in range(0, 20):  # a run that never goes quiet is still written after max_delay_s
        worker.mark("c", at=10.0 + at * 0.1)
    assert worker.due(11.99)[0] == ["a", "b"]
    assert "c" in worker.due(12.0)[0]


def test_rewrites_run_on_the_worker_thread_and_failures_are_retried():
    seen: list[tuple[str, str]] = []
    failures = {"flaky": 1}

    def rewrite(run_id: str) -> None:
        seen.append((run_id, threading.current_thread().name))
        if failures.get(run_id, 0) > 0:
            failures[run_id] -= 1
            raise PeerUnavailableError("store restarting")
        if run_id == "gone":
            raise RemoteError("not_found", "unknown run 'gone'")

    worker = RunWorker(rewrite, quiet_s=0.05, max_delay_s=0.5, retry_s=0.05)
    worker.start()
    try:
        for _ in range(5):
            worker.mark("steady")
        worker.mark("flaky")
        worker.mark("gone")
        wait_for(lambda: worker.idle() and worker.rewrites == 2, 10, "both runs written")
    finally:
        worker.stop()
    runs = [run for run, _ in seen]
    assert runs.count("steady") == 1  # five marks, one rewrite
    assert runs.count("flaky") == 2  # failed once, retried
    assert runs.count("gone") == 1  # a run the store does not know is not retried
    assert {thread for _, thread in seen} == {"viz-worker"}
    assert worker.failures == 2
