"""A client of a running deployment: submit tasks, follow runs, give feedback, reuse skills.

Used by the CLI and the benchmark; any Zenoh client in any language can do the same with the
documented keys and msgpack schemas (see the README).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from common.contracts.artifact import Artifact, ArtifactHeader, ErrorRecord, Feedback, TaskRequest
from common.contracts.errors import Gta2Error
from common.contracts.messages import PromptQuery, PromptReply, RunDetail
from common.runtime.bus import Bus
from common.runtime.store_client import StoreClient, request_patiently

Event = Artifact | ErrorRecord
"""What a follower reports: a newly committed artifact or error record."""


class Gta2Client:
    """High-level operations over the store and the run announcements."""

    def __init__(self, bus: Bus, *, patience_s: float = 30.0) -> None:
        self.bus = bus
        self.store = StoreClient(bus, patience_s=patience_s)

    def submit(self, request: TaskRequest) -> str:
        """Submit a task (acknowledged by the store); returns the run id."""
        return self.store.submit(request)

    def wait(
        self,
        run_id: str,
        *,
        timeout_s: float = 600.0,
        on_event: Callable[[Event], None] | None = None,
        since: RunDetail | None = None,
    ) -> RunDetail:
        """Follow a run until it is completed or stuck on an error; returns its detail.

        ``on_event`` receives every artifact (full, read from the store) and error record
        committed after ``since`` (default: everything). Raises TimeoutError after
        ``timeout_s``.
        """
        changed = threading.Event()
        self.bus.subscribe(self.bus.keys.run_all(run_id), lambda _m, _k: changed.set())
        seen_artifacts = {(h.stage, h.version) for h in since.artifacts} if since else set()
        seen_errors = {e.id for e in since.errors} if since else set()
        deadline = time.monotonic() + timeout_s
        while True:
            changed.clear()
            detail = self.store.run(run_id)
            for header in detail.artifacts:
                if (header.stage, header.version) not in seen_artifacts:
                    seen_artifacts.add((header.stage, header.version))
                    if on_event is not None:
                        on_event(self.store.read(run_id, header.stage, header.version))
            for error in detail.errors:
                if error.id not in seen_errors:
                    seen_errors.add(error.id)
                    if on_event is not None:
                        on_event(error)
            if detail.run.status in ("completed", "error"):
                return detail
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise TimeoutError(
                    f"run {run_id} still {detail.run.status} after {timeout_s:.0f} s"
                )
            # Announcements wake us at once; the periodic re-read is a backstop only.
            changed.wait(timeout=min(remaining, 2.0))

    def prompt(self, query: PromptQuery) -> PromptReply:
        """What a role's provider is sent for a run, from the agents service hosting it."""
        key = self.bus.keys.service_call("agents", "prompt")
        return request_patiently(
            self.bus, key, query, PromptReply, patience_s=self.store.patience_s
        )

    def feedback(self, feedback: Feedback) -> Feedback:
        """Send targeted feedback (text, edit or retry) to one stage."""
        return self.store.feedback(feedback)

    def latest(self, run_id: str) -> dict[str, ArtifactHeader]:
        """Stage → latest header of a run (re-groundings made while a program ran aside)."""
        out: dict[str, ArtifactHeader] = {}
        for header in self.store.run(run_id).artifacts:
            if header.reground is None:
                out[header.stage] = header
        return out

    def check_stage_exists(self, run_id: str, stage: str) -> None:
        """Raise if the run has neither an artifact nor an error for ``stage``."""
        detail = self.store.run(run_id)
        if not any(h.stage == stage for h in detail.artifacts) and not any(
            e.stage == stage for e in detail.errors
        ):
            raise Gta2Error(f"run {run_id} has no {stage} yet")
