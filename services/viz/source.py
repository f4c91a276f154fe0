"""Read a run's records from the store, with a small cache of artifact contents.

Artifacts are immutable once committed, so a version read once (or carried whole by its
announcement) never needs reading again; the cache keeps the runs touched most recently.
"""

from __future__ import annotations

import threading
from collections import OrderedDict

from common.contracts.artifact import Artifact
from common.contracts.stages import Stage
from common.runtime.store_client import StoreClient
from services.viz.recording import RunRecord


class ArtifactCache:
    """(run, stage, version) → Artifact for the ``max_runs`` most recently used runs."""

    def __init__(self, max_runs: int = 8) -> None:
        self.max_runs = max_runs
        self._runs: OrderedDict[str, dict[tuple[Stage, int], Artifact]] = OrderedDict()
        self._lock = threading.Lock()

    def put(self, artifact: Artifact) -> None:
        """Remember an artifact (thread-safe: called from bus callbacks too)."""
        with self._lock:
            run = self._touch(artifact.run_id)
            run[(artifact.stage, artifact.version)] = artifact

    def get(self, run_id: str, stage: Stage, version: int) -> Artifact | None:
        """A cached artifact, or None."""
        with self._lock:
            run = self._runs.get(run_id)
            return None if run is None else run.get((stage, version))

    def _touch(self, run_id: str) -> dict[tuple[Stage, int], Artifact]:
        run = self._runs.pop(run_id, None) or {}
        self._runs[run_id] = run
        while len(self._runs) > self.max_runs:
            self._runs.popitem(last=False)
        return run


def load_record(store: StoreClient, run_id: str, cache: ArtifactCache) -> RunRecord:
    """The run's detail and every artifact version (from the cache where possible)."""
    detail = store.run(run_id)
    artifacts: dict[tuple[Stage, int], Artifact] = {}
    for header in detail.artifacts:
        artifact = cache.get(run_id, header.stage, header.version)
        if artifact is None:
            artifact = store.read(run_id, header.stage, header.version)
            cache.put(artifact)
        artifacts[(header.stage, header.version)] = artifact
    return RunRecord(detail=detail, artifacts=artifacts)
