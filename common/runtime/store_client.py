"""Typed client of the store service, over the bus.

Every call is an acknowledged Zenoh query. Calls retry while the store is unreachable (it may
be restarting under the supervisor) up to ``patience_s``; commits are idempotent in the store,
so a retried commit never creates a second version.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from typing import TypeVar

from common.contracts.artifact import (
    Artifact,
    ArtifactCommit,
    ArtifactHeader,
    ErrorRecord,
    Feedback,
    ProviderCall,
    TaskRequest,
)
from common.contracts.base import Model
from common.contracts.errors import PeerUnavailableError
from common.contracts.messages import (
    ArtifactQuery,
    ArtifactReply,
    CommitReply,
    Empty,
    FeedbackReply,
    PendingQuery,
    PendingReply,
    RobotQueues,
    RunDetail,
    RunList,
    RunListQuery,
    RunQuery,
    Skill,
    SkillList,
    SkillQuery,
    SkillSave,
    SubmitReply,
    WorkItem,
)
from common.contracts.stages import Stage
from common.runtime.bus import Bus
from common.runtime.lru import LruCache

log = logging.getLogger(__name__)
T = TypeVar("T")


def request_patiently(
    bus: Bus,
    key: str,
    message: Model,
    reply_type: type[T],
    *,
    patience_s: float,
    timeout_s: float | None = None,
) -> T:
    """``bus.request``, asked again with backoff while nobody answers, for up to
    ``patience_s`` seconds: a peer restarting, or one a session just opened has not yet
    discovered, answers a moment later."""
    deadline = time.monotonic() + patience_s
    delay = 0.05
    while True:
        try:
            return bus.request(key, message, reply_type, timeout_s=timeout_s)
        except PeerUnavailableError:
            if time.monotonic() + delay > deadline:
                raise
            log.debug("nobody answers on %s, retrying in %.2f s", key, delay)
            time.sleep(delay)  # backoff between attempts of a client call, not a test wait
            delay = min(delay * 2, 1.0)


class StoreClient:
    """The store's queryables as methods."""

    def __init__(
        self,
        bus: Bus,
        *,
        patience_s: float = 30.0,
        timeout_s: float | None = None,
        cache_size: int = 8,
    ):
        self.bus = bus
        self.keys = bus.keys
        self.patience_s = patience_s
        self.timeout_s = timeout_s
        # A committed version never changes: reads of an explicit version are cached.
        self._versions: LruCache[tuple[str, str, int], Artifact] = LruCache(cache_size)
        self._reading = threading.local()

    def _call(self, key: str, message: Model, reply_type: type[T]) -> T:
        return request_patiently(
            self.bus, key, message, reply_type, patience_s=self.patience_s, timeout_s=self.timeout_s
        )

    # --- runs and artifacts -------------------------------------------------------------
    def submit(self, request: TaskRequest) -> str:
        """Create a run; returns its id."""
        return self._call(self.keys.task_submit(), request, SubmitReply).run_id

    def commit(self, commit: ArtifactCommit) -> CommitReply:
        """Commit a new artifact version (acknowledged after the transaction commits)."""
        return self._call(self.keys.store("commit"), commit, CommitReply)

    def commit_error(self, error: ErrorRecord) -> ErrorRecord:
        """Store a stage failure."""
        return self._call(self.keys.store("error"), error, ErrorRecord)

    def read(self, run_id: str, stage: Stage, version: int | None = None) -> Artifact:
        """One artifact (latest version when ``version`` is None; explicit versions cached)."""
        started = time.perf_counter()
        try:
            query = ArtifactQuery(run_id=run_id, stage=stage, version=version)
            if version is None:
                return self._call(self.keys.store("read"), query, ArtifactReply).artifact
            return self._versions.get_or_create(
                (run_id, stage, version),
                lambda: self._call(self.keys.store("read"), query, ArtifactReply).artifact,
            )
        finally:
            self._reading.seconds = self.reading_s() + time.perf_counter() - started

    def remember(self, artifact: Artifact) -> None:
        """Keep an artifact the store announced whole: a later :meth:`read` of its version
        is answered without asking the store."""
        self._versions.put((artifact.run_id, artifact.stage, artifact.version), artifact)

    def reading_s(self) -> float:
        """Seconds the calling thread has spent in :meth:`read` so far (a stage worker
        reports the difference over one work item as its ``read_s``)."""
        return getattr(self._reading, "seconds", 0.0)

    def provider_calls(self, run_id: str) -> list[ProviderCall]:
        """Every provider call recorded in a run's artifacts, in commit order — the
        :class:`common.lib.providers.replay.CallSource` that replay providers read."""
        headers = sorted(
            self.run(run_id).artifacts, key=lambda h: (h.created_at, h.stage, h.version)
        )
        return [call for header in headers for call in header.provenance.calls]

    def run(self, run_id: str) -> RunDetail:
        """Everything recorded about a run (headers, errors, feedback)."""
        return self._call(self.keys.store("run"), RunQuery(run_id=run_id), RunDetail)

    def queues(self) -> RobotQueues:
        """Every robot's queue: open runs, the oldest one's wait, the robot's pace."""
        return self._call(self.keys.store("queues"), Empty(), RobotQueues)

    def runs(self, limit: int = 50, tag: dict[str, str] | None = None) -> RunList:
        """Runs, newest first."""
        query = RunListQuery(limit=limit, tag=tag or {})
        return self._call(self.keys.store("runs"), query, RunList)

    def pending(
        self, stage: Stage, *, robot_id: str | None = None, run_id: str | None = None
    ) -> list[WorkItem]:
        """Work whose inputs exist and whose ``stage`` output is missing or stale."""
        return self.pending_work(stage, robot_id=robot_id, run_id=run_id).items

    def pending_work(
        self, stage: Stage, *, robot_id: str | None = None, run_id: str | None = None
    ) -> PendingReply:
        """:meth:`pending`'s items, and the runs whose work waits for an earlier run."""
        query = PendingQuery(stage=stage, robot_id=robot_id, run_id=run_id)
        return self._call(self.keys.store("pending"), query, PendingReply)

    def feedback(self, feedback: Feedback) -> Feedback:
        """Send targeted feedback; returns it with its id."""
        reply = self._call(self.keys.run_feedback(feedback.run_id), feedback, FeedbackReply)
        return reply.feedback

    def headers(self, run_id: str, stage: Stage) -> list[ArtifactHeader]:
        """Every version's header of one stage of a run, oldest first."""
        return [h for h in self.run(run_id).artifacts if h.stage == stage]

    # --- skills -------------------------------------------------------------------------
    def save_skill(self, save: SkillSave) -> Skill:
        """Save a run's decomposition + lifted skill as a named skill."""
        return self._call(self.keys.store("skills/save"), save, Skill)

    def skill(self, name: str) -> Skill:
        """A stored skill by name."""
        return self._call(self.keys.store("skills/get"), SkillQuery(name=name), Skill)

    def skills(self) -> list[Skill]:
        """Every stored skill."""
        return self._call(self.keys.store("skills/list"), Empty(), SkillList).skills

    def wait_ready(self, timeout_s: float = 30.0) -> None:
        """Block until the store answers (used by clients that start with the services)."""
        previous, self.patience_s = self.patience_s, timeout_s
        try:
            self.runs(limit=1)
        finally:
            self.patience_s = previous


def wait_until(
    condition: Callable[[], T], timeout_s: float, interval_s: float = 0.05, what: str = "condition"
) -> T:
    """Poll ``condition`` until it returns something truthy; TimeoutError after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            raise TimeoutError(f"{what} not met within {timeout_s:.1f} s")
        time.sleep(interval_s)
