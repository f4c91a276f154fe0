"""Store service: the source of truth of gta2 (DESIGN §2–§4).

Serves ``task/submit`` and ``store/**`` (commit, error, read, run, runs, pending, skills) and
``run/*/feedback``. A commit is acknowledged only after its database transaction commits, and
only then announced on ``run/<id>/<stage>``. On PostgreSQL several instances may serve at
once; each query is answered by one of them.

A submission is admitted only for a robot that is alive and offers the scene
(:mod:`services.store.roster`); a run whose robot has been gone for
``store.robot_absent_deadline_s`` fails with a stored reason on the stages the robot would
have produced, instead of waiting forever.
"""

from __future__ import annotations

import argparse
import threading
from itertools import pairwise
from pathlib import Path

from common.contracts import codec
from common.contracts.artifact import (
    Artifact,
    ArtifactCommit,
    ErrorRecord,
    Feedback,
    Provenance,
    TaskRequest,
    utc_now,
)
from common.contracts.errors import (
    BusyError,
    Gta2Error,
    NotFoundError,
    SchemaError,
    ValidationFailedError,
)
from common.contracts.messages import (
    ArtifactAnnouncement,
    ArtifactQuery,
    ArtifactReply,
    CommitReply,
    Empty,
    FeedbackReply,
    PendingQuery,
    PendingReply,
    RobotQueue,
    RobotQueues,
    RunDetail,
    RunInfo,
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
from common.contracts.stages import STAGE_TABLE
from common.runtime.bus import Bus
from common.runtime.lru import LruCache
from common.runtime.service import Service, run_service
from common.runtime.settings import Settings
from services.store.db import StoreDB
from services.store.engines import Engine, PostgresEngine, SqliteEngine
from services.store.pending import QUEUED_STAGES, RunRecords, pending_item, run_status
from services.store.roster import ROBOT_DRIVER, RobotRoster

DEFAULT_RUN_PACE_S = 10.0
"""The pace assumed for a robot that has finished no run yet (s per run)."""

ROBOT_STAGES = tuple(spec.stage for spec in STAGE_TABLE if spec.service == ROBOT_DRIVER)
"""The stages a robot produces itself; nobody else can, so they fail when it is gone."""


def store_engine(settings: Settings, path: Path | None = None) -> Engine:
    """The database ``settings.store`` names (``path`` overrides the SQLite file)."""
    if settings.store.backend == "postgres":
        return PostgresEngine(settings.store.postgres_dsn)
    return SqliteEngine(
        path or settings.store_path,
        synchronous=settings.store.synchronous,
        checkpoint_every_s=settings.store.checkpoint_every_s,
    )


class StoreService(Service):
    """Skill store: runs, versioned artifacts with lineage, errors, feedback, skills."""

    name = "store"

    def __init__(
        self, settings: Settings, instance: str | None = None, path: Path | None = None
    ) -> None:
        super().__init__(settings, instance)
        self.db = StoreDB(store_engine(settings, path))
        # A committed version never changes, on any instance: the recent ones answer reads
        # from memory (every stage of a run reads its observation, megabytes, from here).
        self._recent: LruCache[tuple[str, str, int], Artifact] = LruCache(
            settings.store.cache_artifacts
        )

    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        parser.add_argument(
            "--db", type=Path, help="SQLite file (default: <data_dir>/store.sqlite3)"
        )

    @classmethod
    def from_arguments(cls, settings: Settings, args: argparse.Namespace) -> StoreService:
        return cls(settings, instance=args.instance, path=args.db)

    def health_detail(self) -> dict[str, str]:
        return {"db": self.db.engine.describe(), "backend": self.db.engine.backend}

    def setup(self, bus: Bus) -> None:
        self.roster = RobotRoster(bus)
        self.roster.watch()
        self._absence_watch = threading.Thread(
            target=self._watch_absent_robots, name="absent-robots", daemon=True
        )
        self._absence_watch.start()

    def teardown(self) -> None:
        self._absence_watch.join(timeout=5.0)
        self.db.close()

    # --- robots that vanished -----------------------------------------------------------
    def _watch_absent_robots(self) -> None:
        """Fail the robot stages of runs whose robot is gone past its deadline; again every
        deadline while it stays gone (feedback may have asked for new robot work)."""
        deadline_s = self.settings.store.robot_absent_deadline_s
        last_sweep: dict[str, float] = {}
        while not self._stop.wait(min(1.0, deadline_s / 4)):
            try:
                for robot_id in self.db.robot_ids():
                    absent_s = self.roster.absent_for(robot_id)
                    if absent_s < deadline_s:
                        last_sweep.pop(robot_id, None)
                    elif absent_s - last_sweep.get(robot_id, -deadline_s) >= deadline_s:
                        last_sweep[robot_id] = absent_s
                        self._fail_robot_stages(robot_id, absent_s)
            except Gta2Error as exc:  # the database out of reach: the next round tries again
                self.log.warning("absent-robot sweep failed: %s", exc)

    def _fail_robot_stages(self, robot_id: str, absent_s: float) -> None:
        deadline_s = self.settings.store.robot_absent_deadline_s
        for run_id in self.db.run_ids(limit=1_000_000, robot_id=robot_id, newest_first=False):
            records = RunRecords.load(self.db, run_id)
            for stage in ROBOT_STAGES:
                work = pending_item(records, stage)
                if work is None:
                    continue
                record = ErrorRecord(
                    run_id=run_id,
                    stage=stage,
                    inputs=work.inputs,
                    feedback_id=work.feedback.id if work.feedback else None,
                    code="unavailable",
                    reason=f"robot {robot_id} has been gone for {absent_s:.0f} s "
                    f"(store.robot_absent_deadline_s = {deadline_s:g})",
                    retryable=True,
                    hint=f"start robot {robot_id}, then 'gta2 retry {run_id} --stage {stage}'",
                    producer=f"store/{self.instance}",
                )
                self.error(record, "")
                self.log.warning("run %s: %s", run_id, record.summary())

    # --- announcements ------------------------------------------------------------------
    def _announce(self, artifact: Artifact) -> None:
        assert self.bus is not None
        size = artifact.content_bytes
        if size is None:
            size = len(codec.pack(artifact.content))
        small = size <= self.settings.store.announce_content_max_bytes
        announcement = ArtifactAnnouncement(
            header=artifact.header(), artifact=artifact if small else None
        )
        self.bus.put(self.bus.keys.run_stage(artifact.run_id, artifact.stage), announcement)

    # --- handlers -----------------------------------------------------------------------
    def submit(self, request: TaskRequest, _key: str) -> SubmitReply:
        self.roster.admit(request)
        self._check_queue(request.robot_id)
        skill = self.db.skill(request.skill) if request.skill else None
        run_id, artifact = self.db.create_run(request)
        self._announce(artifact)
        if skill is not None:
            self._commit_skill(run_id, skill)
        self.log.info(
            "run %s submitted: %r on %s/%s seed %d",
            run_id,
            request.instruction,
            request.robot_id,
            request.scene,
            request.seed,
        )
        return SubmitReply(run_id=run_id)

    def _check_queue(self, robot_id: str) -> None:
        """A robot's queue holds at most ``store.max_open_runs_per_robot`` unfinished runs;
        beyond, a submission is refused (never dropped) with when to ask again: the robot's
        recent pace (median time between its evaluations) times the runs over the bound."""
        bound = self.settings.store.max_open_runs_per_robot
        queued, _oldest = self.db.open_runs(robot_id)
        if queued < bound:
            return
        pace_s = self._pace_s(robot_id) or DEFAULT_RUN_PACE_S
        retry_after_s = round(max(pace_s, 0.5) * (queued - bound + 1), 1)
        raise BusyError(
            f"robot {robot_id} has {queued} runs queued (store.max_open_runs_per_robot = "
            f"{bound}); ask again in {retry_after_s:g} s",
            hint="wait for runs to finish, submit to another robot, or raise the bound",
            retry_after_s=retry_after_s,
        )

    def _pace_s(self, robot_id: str) -> float | None:
        """Median time between the robot's latest evaluations (s); None before two."""
        times = self.db.evaluation_times(robot_id)
        gaps = sorted((b - a).total_seconds() for a, b in pairwise(times))
        return gaps[len(gaps) // 2] if gaps else None

    def queues(self, _query: Empty, _key: str) -> RobotQueues:
        """Every robot's queue: open runs, the oldest one's wait, the robot's pace."""
        now = utc_now()
        robots = []
        for robot_id in sorted(set(self.db.robot_ids()) | set(self.roster.alive())):
            count, oldest = self.db.open_runs(robot_id)
            robots.append(
                RobotQueue(
                    robot_id=robot_id,
                    open_runs=count,
                    oldest_wait_s=(now - oldest).total_seconds() if oldest else None,
                    pace_s=self._pace_s(robot_id),
                )
            )
        return RobotQueues(robots=robots)

    def _commit_skill(self, run_id: str, skill: Skill) -> None:
        provenance = Provenance(
            producer=f"store/{self.instance}", provider="skill", model=skill.name
        )
        decomposition, _ = self.db.commit(
            ArtifactCommit(
                run_id=run_id,
                stage="decomposition",
                inputs={"request": 1},
                provenance=provenance,
                content=skill.decomposition,
            )
        )
        self._announce(decomposition)
        lifted, _ = self.db.commit(
            ArtifactCommit(
                run_id=run_id,
                stage="lifted_skill",
                inputs={"decomposition": decomposition.version},
                provenance=provenance,
                content=skill.lifted_skill,
            )
        )
        self._announce(lifted)

    def commit(self, commit: ArtifactCommit, _key: str) -> CommitReply:
        artifact, created = self.db.commit(commit)
        self._recent.put((artifact.run_id, artifact.stage, artifact.version), artifact)
        if created:
            self._announce(artifact)
        return CommitReply(header=artifact.header(), created=created)

    def error(self, record: ErrorRecord, _key: str) -> ErrorRecord:
        stored = self.db.add_error(record)
        assert self.bus is not None
        self.bus.put(self.bus.keys.run_error(record.run_id, record.stage), stored)
        return stored

    def read(self, query: ArtifactQuery, _key: str) -> ArtifactReply:
        if query.version is None:
            return ArtifactReply(artifact=self.db.read(query.run_id, query.stage))
        artifact = self._recent.get_or_create(
            (query.run_id, query.stage, query.version),
            lambda: self.db.read(query.run_id, query.stage, query.version),
        )
        return ArtifactReply(artifact=artifact)

    def _run_info(self, run_id: str, records: RunRecords) -> RunInfo:
        info = self.db.run_info(run_id)
        status = run_status(records)
        success = None
        if status == "completed":
            success = bool(self.db.read(run_id, "evaluation").content.success)
        return info.model_copy(update={"status": status, "success": success})

    def run_detail(self, query: RunQuery, _key: str) -> RunDetail:
        records = RunRecords.load(self.db, query.run_id)
        return RunDetail(
            run=self._run_info(query.run_id, records),
            artifacts=records.headers,
            errors=records.errors,
            feedback=records.feedback,
        )

    def runs(self, query: RunListQuery, _key: str) -> RunList:
        ids = self.db.run_ids(limit=query.limit, tags=query.tag)
        return RunList(runs=[self._run_info(i, RunRecords.load(self.db, i)) for i in ids])

    def pending(self, query: PendingQuery, _key: str) -> PendingReply:
        if query.run_id is not None:
            ids = [query.run_id]
            info = self.db.run_info(query.run_id)
            if query.robot_id is not None and info.request.robot_id != query.robot_id:
                ids = []
        else:
            ids = self.db.run_ids(limit=1_000_000, robot_id=query.robot_id, newest_first=False)
        items: list[WorkItem] = []
        waiting: dict[str, str] = {}
        for run_id in ids:
            records = RunRecords.load(self.db, run_id)
            work = pending_item(records, query.stage)
            if work is None:
                continue
            if query.stage in QUEUED_STAGES and query.stage not in records.latest():
                ahead = self.db.run_ahead(run_id)
                if ahead is not None:
                    waiting[run_id] = ahead
                    continue
            items.append(
                WorkItem(
                    run_id=run_id,
                    stage=query.stage,
                    inputs=work.inputs,
                    request=self.db.run_info(run_id).request,
                    feedback=work.feedback,
                )
            )
            if len(items) >= query.limit:
                break
        return PendingReply(items=items, waiting=waiting)

    def feedback(self, feedback: Feedback, key: str) -> FeedbackReply:
        run_key = self.bus.keys.parse_run(key) if self.bus else None
        if run_key is None or run_key.run_id != feedback.run_id:
            raise SchemaError(
                f"feedback for run {feedback.run_id} was sent to {key}; send it to "
                f"the run's own feedback key"
            )
        stored = self.db.add_feedback(feedback)
        assert self.bus is not None
        self.bus.put(self.bus.keys.run_feedback_announce(stored.run_id, stored.stage), stored)
        self.log.info("feedback %s for %s/%s", stored.id, stored.run_id, stored.stage)
        return FeedbackReply(feedback=stored)

    def get_skill(self, query: SkillQuery, _key: str) -> Skill:
        """A stored skill by name."""
        return self.db.skill(query.name)

    def list_skills(self, _query: Empty, _key: str) -> SkillList:
        """Every stored skill."""
        return SkillList(skills=self.db.skills())

    def save_skill(self, save: SkillSave, _key: str) -> Skill:
        try:
            decomposition = self.db.read(save.run_id, "decomposition").content
            lifted = self.db.read(save.run_id, "lifted_skill").content
        except NotFoundError as exc:
            raise ValidationFailedError(
                f"run {save.run_id} has no decomposition and lifted skill to save ({exc.message})"
            ) from exc
        skill = Skill(
            name=save.name,
            description=save.description,
            instruction=self.db.run_info(save.run_id).request.instruction,
            decomposition=decomposition,
            lifted_skill=lifted,
            source_run=save.run_id,
        )
        return self.db.save_skill(skill, overwrite=save.overwrite)


def main() -> int:
    """``python -m services.store``."""
    return run_service(StoreService)
