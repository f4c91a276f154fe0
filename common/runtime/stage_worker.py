"""The engine of every stage-producing service: find work, do it once, commit, report.

A :class:`StageWorker` produces one stage. It is woken by the store's announcements of its
input stages and of feedback addressed to it, and on start by a catch-up query; for each run
it asks the store for pending work (inputs present, output missing or stale, or unconsumed
feedback), runs the service's ``process`` function, and commits the result — or an
:class:`~common.contracts.artifact.ErrorRecord` when it fails. Processing is idempotent per
(stage, input versions, feedback id): the store returns the existing version for a repeat.

Work is partitioned (e.g. by robot id): each partition has its own thread, so one slow robot
never blocks another. Work the store holds back for an earlier run (a robot's runs execute in
submission order) is looked for again once that run has produced the stage or failed.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

from common.contracts.artifact import (
    Artifact,
    ArtifactCommit,
    ErrorRecord,
    Feedback,
    Provenance,
    ProviderCall,
    RegroundMark,
    StageContent,
    StageTiming,
    utc_now,
)
from common.contracts.errors import Gta2Error
from common.contracts.messages import (
    ArtifactAnnouncement,
    ArtifactHeader,
    ArtifactReply,
    CommitReply,
    WorkItem,
)
from common.contracts.stages import STAGE_INPUTS, Stage
from common.runtime.bus import Bus
from common.runtime.output import StageOutput
from common.runtime.store_client import StoreClient

log = logging.getLogger(__name__)


SETTLED_MEMORY = 1024
"""How many recently settled runs a worker remembers."""

LANGUAGE_MODEL_PROVIDERS = frozenset({"anthropic", "openai", "gemini"})
"""Providers whose output can be repaired from an error's text (rules and edits cannot)."""

Process = Callable[[WorkItem], StageOutput]
Partition = Callable[[WorkItem], str]


class ProducerClock:
    """Times one piece of a producer's work from its creation: its store reads and the rest
    (see :class:`~common.contracts.artifact.StageTiming`)."""

    def __init__(self, store: StoreClient) -> None:
        self.store = store
        self.started_at = utc_now()
        self._started = time.monotonic()
        self._read_before = store.reading_s()

    def provenance(self, producer: str, output: StageOutput) -> Provenance:
        """The provenance of ``output``, timed up to now."""
        latency = time.monotonic() - self._started
        read_s = self.store.reading_s() - self._read_before
        tokens_in, tokens_out = output.tokens()
        return Provenance(
            producer=producer,
            provider=output.provider,
            model=output.model,
            latency_s=latency,
            tokens_in=tokens_in,
            tokens_out=tokens_out,
            calls=output.calls,
            timing=StageTiming(
                started_at=self.started_at,
                read_s=read_s,
                compute_s=max(0.0, latency - read_s),
                sent_at=utc_now(),
            ),
        )


def commit_reground(
    store: StoreClient,
    *,
    stage: Stage,
    inputs: dict[str, int],
    mark: RegroundMark,
    run_id: str,
    provenance: Provenance,
    content: StageContent,
) -> ArtifactReply:
    """Commit an artifact made while a program runs (marked ``mark``); the reply carries
    it whole."""
    commit = ArtifactCommit(
        run_id=run_id,
        stage=stage,
        inputs=inputs,  # type: ignore[arg-type]
        reground=mark,
        provenance=provenance,
        content=content,
    )
    reply = store.commit(commit)
    artifact = Artifact(**dict(reply.header), content=commit.content)
    log.info(
        "%s v%d of %s committed (re-grounding)", commit.stage, reply.header.version, commit.run_id
    )
    return ArtifactReply(artifact=artifact)


def _item_key(item: WorkItem) -> tuple:
    feedback_id = item.feedback.id if item.feedback else None
    return (item.run_id, tuple(sorted(item.inputs.items())), feedback_id)


def _one_partition(_item: WorkItem) -> str:
    return "default"


@dataclass(kw_only=True, eq=False)
class StageWorker:
    """Produces ``stage`` for every pending work item, committing through ``store``."""

    stage: Stage
    bus: Bus
    store: StoreClient
    process: Process
    producer: str
    robot_id: str | None = None
    partition: Partition = _one_partition
    on_committed: Callable[[WorkItem, CommitReply], None] | None = None
    attempts: int = 3
    retry_delay_s: float = 1.0
    max_repairs: int = 0
    """Rounds of repair feedback an input written by a language model gets when this stage
    fails because of it (the error names it as its ``cause``); 0: none."""
    _triggers: queue.Queue[str | None] = field(default_factory=queue.Queue, init=False)
    _partitions: dict[str, queue.Queue[WorkItem | None]] = field(default_factory=dict, init=False)
    _threads: list[threading.Thread] = field(default_factory=list, init=False)
    _in_flight: set[tuple] = field(default_factory=set, init=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, init=False)
    _stopped: threading.Event = field(default_factory=threading.Event, init=False)
    _waiters: dict[str, set[str]] = field(default_factory=dict, init=False)
    """Run id → the runs whose work waits for it."""
    _settled: deque[str] = field(default_factory=lambda: deque(maxlen=SETTLED_MEMORY), init=False)
    """Runs seen producing this stage or failing lately (a wait the store reports for one of
    them was answered before it ended)."""

    # --- lifetime -----------------------------------------------------------------------
    def start(self) -> None:
        """Start the dispatcher.

        The owning service subscribes to ``run/*/*`` and ``run/*/feedback/*`` (its manifest)
        and hands what arrives to :meth:`on_announcement` and :meth:`on_feedback`.
        """
        dispatcher = threading.Thread(
            target=self._dispatch_loop, name=f"{self.stage}:dispatch", daemon=True
        )
        dispatcher.start()
        self._threads.append(dispatcher)
        # Announcements made while the store was out of reach (restarted, or a link between
        # hosts cut) never arrive: whenever a store instance comes into view, catch up.
        self.bus.watch_alive(self.bus.keys.alive_instances("store"), self._on_store_token)

    def _on_store_token(self, _key: str, alive: bool) -> None:
        if alive:
            self.catch_up()

    def catch_up(self) -> None:
        """Queue every pending item of this stage (after a restart)."""
        self._triggers.put("*")

    def stop(self) -> None:
        """Stop the threads after their current item."""
        self._stopped.set()
        self._triggers.put(None)
        for partition in list(self._partitions.values()):
            partition.put(None)

    def queue_depth(self) -> int:
        """Items waiting or in progress."""
        with self._lock:
            return len(self._in_flight)

    # --- triggers -----------------------------------------------------------------------
    def on_announcement(self, announcement: ArtifactAnnouncement, _key: str) -> None:
        """Wake up for a run when one of this stage's inputs was committed."""
        header: ArtifactHeader = announcement.header
        if header.stage in STAGE_INPUTS[self.stage]:
            if announcement.artifact is not None:
                self.store.remember(announcement.artifact)  # read without a round trip
            self._triggers.put(header.run_id)
        elif header.stage == self.stage:
            self._settle(header.run_id)

    def on_error(self, record: ErrorRecord, _key: str) -> None:
        """Wake up the runs waiting for a run that stopped with an error."""
        self._settle(record.run_id)

    def _settle(self, run_id: str) -> None:
        with self._lock:
            self._settled.append(run_id)
            waiters = self._waiters.pop(run_id, set())
        for waiter in sorted(waiters):
            self._triggers.put(waiter)

    def _wait_for(self, waiting: dict[str, str]) -> None:
        released = []
        with self._lock:
            for run_id, ahead in waiting.items():
                if ahead in self._settled:
                    released.append(run_id)
                else:
                    self._waiters.setdefault(ahead, set()).add(run_id)
        for run_id in released:
            self._triggers.put(run_id)

    def on_feedback(self, feedback: Feedback, _key: str) -> None:
        """Wake up for a run when feedback addressed to this stage was committed."""
        if feedback.stage == self.stage:
            self._triggers.put(feedback.run_id)

    def trigger(self, run_id: str) -> None:
        """Look for work of one run now."""
        self._triggers.put(run_id)

    def _dispatch_loop(self) -> None:
        while not self._stopped.is_set():
            run_id = self._triggers.get()
            if run_id is None:
                return
            try:
                work = self.store.pending_work(
                    self.stage,
                    robot_id=self.robot_id,
                    run_id=None if run_id == "*" else run_id,
                )
            except Gta2Error as exc:
                log.warning("%s: pending query failed (%s); retrying later", self.stage, exc)
                self._retry_trigger_later(run_id)
                continue
            self._wait_for(work.waiting)
            for item in work.items:
                self._enqueue(item)

    def _retry_trigger_later(self, run_id: str) -> None:
        timer = threading.Timer(1.0, self._triggers.put, args=(run_id,))
        timer.daemon = True
        timer.start()

    def _enqueue(self, item: WorkItem) -> None:
        key = _item_key(item)
        with self._lock:
            if key in self._in_flight:
                return
            self._in_flight.add(key)
            name = self.partition(item)
            if name not in self._partitions:
                self._partitions[name] = queue.Queue()
                thread = threading.Thread(
                    target=self._work_loop,
                    args=(self._partitions[name],),
                    name=f"{self.stage}:{name}",
                    daemon=True,
                )
                thread.start()
                self._threads.append(thread)
            self._partitions[name].put(item)

    # --- work ---------------------------------------------------------------------------
    def _work_loop(self, items: queue.Queue[WorkItem | None]) -> None:
        while not self._stopped.is_set():
            item = items.get()
            if item is None:
                return
            try:
                self.handle(item)
            finally:
                with self._lock:
                    self._in_flight.discard(_item_key(item))

    def _process_with_retries(self, item: WorkItem) -> StageOutput:
        delay = self.retry_delay_s
        for attempt in range(1, self.attempts + 1):
            try:
                return self.process(item)
            except Gta2Error as exc:
                if not exc.retryable or attempt == self.attempts or self._stopped.is_set():
                    raise
                log.info(
                    "%s for %s: retryable failure (%s), attempt %d/%d in %.1f s",
                    self.stage,
                    item.run_id,
                    exc,
                    attempt,
                    self.attempts,
                    delay,
                )
                self._stopped.wait(delay)
                delay *= 2
        raise AssertionError("unreachable")  # pragma: no cover

    def handle(self, item: WorkItem) -> CommitReply | ErrorRecord | None:
        """Process one item (retrying transient failures) and commit its output or error."""
        feedback_id = item.feedback.id if item.feedback else None
        clock = ProducerClock(self.store)
        try:
            output = self._process_with_retries(item)
        except Gta2Error as exc:
            self.request_repair(item, exc)
            record = self._commit_error(
                item, exc.code, exc.message, exc.retryable, exc.hint, cause=exc.cause
            )
            self.record_reasks(item, getattr(exc, "calls", ()))
            return record
        except Exception as exc:
            log.exception("%s: processing %s failed", self.stage, item.run_id)
            return self._commit_error(
                item,
                "internal",
                f"{type(exc).__name__}: {exc}",
                False,
                "a bug in the service; see its log",
            )
        provenance = clock.provenance(self.producer, output)
        latency = provenance.latency_s
        commit = ArtifactCommit(
            run_id=item.run_id,
            stage=self.stage,
            inputs=item.inputs,
            feedback_id=feedback_id,
            provenance=provenance,
            content=output.content,
        )
        try:
            reply = self.store.commit(commit)
        except Gta2Error as exc:
            log.error("%s: commit for %s failed: %s", self.stage, item.run_id, exc)
            return None
        log.info(
            "%s v%d of %s committed (%.2f s)",
            self.stage,
            reply.header.version,
            item.run_id,
            latency,
        )
        self.record_reasks(item, output.calls)
        if self.on_committed is not None:
            self.on_committed(item, reply)
        return reply

    def record_reasks(self, item: WorkItem, calls: Iterable[ProviderCall]) -> None:
        """Store each re-ask the agent was sent inside its completion as inline repair
        feedback to this stage (after the output or error it led to, so it is never work)."""
        for call in calls:
            if call.reasked is None:
                continue
            try:
                self.store.feedback(
                    Feedback(
                        run_id=item.run_id,
                        stage=self.stage,
                        text=call.reasked,
                        origin="repair",
                        inline=True,
                    )
                )
            except Gta2Error as failure:
                log.warning("%s: re-ask record for %s failed: %s", self.stage, item.run_id, failure)

    def request_repair(self, item: WorkItem, exc: Gta2Error) -> Feedback | None:
        """Send ``exc`` back, as repair feedback, to the agent whose output caused it.

        Only an input named as the error's ``cause`` and written by a language model is
        repaired, at most :attr:`max_repairs` times per stage and run. The feedback is stored
        before the error record, so the run stays running while the agent revises its output
        and the stages after it recompute."""
        cause = exc.cause
        if cause is None or self.max_repairs <= 0 or cause not in item.inputs:
            return None
        try:
            detail = self.store.run(item.run_id)
        except Gta2Error as failure:
            log.warning("%s: no repair for %s: %s", self.stage, item.run_id, failure)
            return None
        header = next(
            (h for h in detail.artifacts if h.stage == cause and h.version == item.inputs[cause]),
            None,
        )
        if header is None or header.provenance.provider not in LANGUAGE_MODEL_PROVIDERS:
            return None
        rounds = sum(
            1 for f in detail.feedback if f.stage == cause and f.origin == "repair" and not f.inline
        )
        if rounds >= self.max_repairs:
            log.warning(
                "%s of %s: %s still rejected after %d repair(s); the run fails",
                self.stage,
                item.run_id,
                cause,
                rounds,
            )
            return None
        text = (
            f"The {self.stage} stage could not use your output: {exc.message}. Revise your "
            "output so that this does not happen again; keep everything the error does not "
            "concern."
        )
        try:
            feedback = self.store.feedback(
                Feedback(run_id=item.run_id, stage=cause, text=text, origin="repair")
            )
        except Gta2Error as failure:
            log.warning("%s: repair feedback for %s failed: %s", self.stage, item.run_id, failure)
            return None
        log.info(
            "%s of %s failed because of %s v%d: repair %d/%d asked",
            self.stage,
            item.run_id,
            cause,
            header.version,
            rounds + 1,
            self.max_repairs,
        )
        return feedback

    def _commit_error(
        self,
        item: WorkItem,
        code: str,
        reason: str,
        retryable: bool,
        hint: str,
        *,
        cause: Stage | None = None,
    ) -> ErrorRecord | None:
        log.warning("%s failed for %s: [%s] %s", self.stage, item.run_id, code, reason)
        record = ErrorRecord(
            run_id=item.run_id,
            stage=self.stage,
            inputs=item.inputs,
            feedback_id=item.feedback.id if item.feedback else None,
            code=code,
            reason=reason,
            retryable=retryable,
            hint=hint,
            cause=cause,
            producer=self.producer,
        )
        try:
            return self.store.commit_error(record)
        except Gta2Error as exc:
            log.error(
                "%s: could not store the error record for %s: %s", self.stage, item.run_id, exc
            )
            return None
