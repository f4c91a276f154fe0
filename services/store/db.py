"""The skill store's database layer: runs, versioned artifacts with lineage, errors, feedback,
skills. No Zenoh here — :mod:`services.store.main` wires it to the bus.

The statements are written once; the engine (:mod:`services.store.engines`: a SQLite file or
a PostgreSQL server) runs them. Every write is one transaction, and a method returns only
after it has committed. Schema migrations run by the schema version the engine keeps.
Payloads are stored as the bus's msgpack encoding of their model; a content of
:data:`BLOB_MIN_BYTES` or more (an observation) is kept once, content-addressed by the SHA-256
of that encoding, however many artifacts carry it.
"""

from __future__ import annotations

import hashlib
import json
import logging
import secrets
from contextlib import AbstractContextManager
from datetime import datetime
from typing import Any

from common.contracts import codec
from common.contracts.artifact import (
    Artifact,
    ArtifactCommit,
    ArtifactHeader,
    ErrorRecord,
    Feedback,
    Provenance,
    RegroundMark,
    TaskRequest,
    utc_now,
)
from common.contracts.base import Model
from common.contracts.errors import (
    ConflictError,
    NotFoundError,
    ValidationFailedError,
    did_you_mean,
)
from common.contracts.messages import RunInfo, Skill
from common.contracts.stages import STAGES, Stage
from services.store.engines import SCHEMA, Connection, Engine

log = logging.getLogger(__name__)

SCHEMA_VERSION = len(SCHEMA)
BLOB_MIN_BYTES = 64 * 1024
"""Encoded contents this large or larger are content-addressed blobs (an observation is
3.4 MB; a program, a few KiB, stays in its row)."""


def canonical_inputs(inputs: dict[str, int]) -> str:
    """Inputs as canonical JSON (sorted keys), the form stored and compared."""
    return json.dumps(dict(sorted(inputs.items())), separators=(",", ":"))


def _dedupe_key(commit: ArtifactCommit) -> str:
    """(inputs, feedback, re-observation point): a repeat of these is the same version."""
    key = canonical_inputs(commit.inputs) + "|" + (commit.feedback_id or "")
    return key + (commit.reground.dedupe_suffix() if commit.reground else "")


def _mark_text(mark: RegroundMark | None) -> str | None:
    return None if mark is None else mark.model_dump_json()


def _mark(text: str | None) -> RegroundMark | None:
    return None if text is None else RegroundMark.model_validate_json(text)


def _pack(model: Model) -> bytes:
    return codec.pack(model)


def _unpack(blob: bytes, model: type[Model]) -> Any:
    return model.model_validate(codec.unpack(blob))


def new_run_id(now: datetime) -> str:
    """Sortable run id: ``YYYYmmdd-HHMMSS-xxxxxx`` (24 random bits; :meth:`StoreDB.create_run`
    draws again where the id is taken)."""
    return f"{now:%Y%m%d-%H%M%S}-{secrets.token_hex(3)}"


class StoreDB:
    """All store operations on one database (:mod:`services.store.engines`); thread-safe."""

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        self._migrate()

    def close(self) -> None:
        """Close the engine's connection."""
        self.engine.close()

    def _migrate(self) -> None:
        with self.engine.reading() as db:
            current = self.engine.schema_version(db)
        if current > SCHEMA_VERSION:
            raise ValidationFailedError(
                f"store {self.engine.describe()} has schema version {current}, newer than "
                f"this release's {SCHEMA_VERSION}",
                hint="upgrade gta2 or use another data dir",
            )
        if current == SCHEMA_VERSION:
            return
        with self.engine.migration_lock(), self.engine.transaction() as db:
            current = self.engine.schema_version(db)  # another instance may have migrated
            for version in range(current + 1, SCHEMA_VERSION + 1):
                log.info("migrating store %s to schema version %d", self.engine.describe(), version)
                for statement in self.engine.migrations[version - 1].split(";"):
                    if statement.strip():
                        db.execute(statement)
            self.engine.set_schema_version(db, SCHEMA_VERSION)

    def transaction(self, lock: str | None = None) -> AbstractContextManager[Connection]:
        """One write transaction; with ``lock`` (a run id, a skill name), no other store
        instance writes under the same name until it ends."""
        return self.engine.transaction(lock)

    # --- runs ---------------------------------------------------------------------------
    def create_run(self, request: TaskRequest, producer: str = "store") -> tuple[str, Artifact]:
        """Create a run and its ``request`` artifact (version 1)."""
        now = utc_now()
        with self.transaction() as db:
            run_id = new_run_id(now)
            while db.execute("SELECT 1 FROM runs WHERE run_id=?", (run_id,)).fetchone():
                run_id = new_run_id(now)  # the same second and the same 24 random bits
            db.execute(
                "INSERT INTO runs (run_id, created_at, robot_id, request, tags) VALUES (?,?,?,?,?)",
                (
                    run_id,
                    now.isoformat(),
                    request.robot_id,
                    _pack(request),
                    json.dumps(request.tags, sort_keys=True),
                ),
            )
            artifact = self._insert_artifact(
                db,
                ArtifactCommit(
                    run_id=run_id,
                    stage="request",
                    provenance=Provenance(producer=producer),
                    content=request,
                ),
                now,
            )
        return run_id, artifact

    def run_info(self, run_id: str) -> RunInfo:
        """The run's request and creation time (status is added by the caller)."""
        with self.engine.reading() as db:
            row = db.execute(
                "SELECT request, created_at FROM runs WHERE run_id=?", (run_id,)
            ).fetchone()
        if row is None:
            raise NotFoundError(f"unknown run {run_id!r}", hint="list runs with 'gta2 runs'")
        return RunInfo(
            run_id=run_id,
            request=_unpack(row[0], TaskRequest),
            created_at=datetime.fromisoformat(row[1]),
        )

    def open_runs(self, robot_id: str) -> tuple[int, datetime | None]:
        """Runs of ``robot_id`` still to finish (neither evaluated nor stopped by an error):
        how many, and when the oldest was submitted."""
        with self.engine.reading() as db:
            row = db.execute(
                "SELECT COUNT(*), MIN(r.created_at) FROM runs r WHERE r.robot_id=? AND NOT "
                "EXISTS (SELECT 1 FROM artifacts a WHERE a.run_id=r.run_id AND "
                "a.stage='evaluation') AND NOT EXISTS (SELECT 1 FROM errors e WHERE "
                "e.run_id=r.run_id)",
                (robot_id,),
            ).fetchone()
        return int(row[0]), datetime.fromisoformat(row[1]) if row[1] else None

    def run_ahead(self, run_id: str) -> str | None:
        """The earliest run submitted to the same robot before ``run_id`` that has neither
        executed nor stopped with an error, or None: a robot works its runs in submission
        order (:data:`~services.store.pending.QUEUED_STAGES`)."""
        with self.engine.reading() as db:
            row = db.execute(
                "SELECT e.run_id FROM runs r JOIN runs e ON e.robot_id=r.robot_id "
                "WHERE r.run_id=? AND (e.created_at < r.created_at OR "
                "(e.created_at = r.created_at AND e.run_id < r.run_id)) AND NOT EXISTS "
                "(SELECT 1 FROM artifacts a WHERE a.run_id=e.run_id AND a.stage='execution') "
                "AND NOT EXISTS (SELECT 1 FROM errors x WHERE x.run_id=e.run_id) "
                "ORDER BY e.created_at, e.run_id LIMIT 1",
                (run_id,),
            ).fetchone()
        return None if row is None else row[0]

    def evaluation_times(self, robot_id: str, limit: int = 10) -> list[datetime]:
        """When the latest runs of ``robot_id`` were evaluated, oldest first."""
        with self.engine.reading() as db:
            rows = db.execute(
                "SELECT a.created_at FROM artifacts a JOIN runs r ON a.run_id=r.run_id "
                "WHERE r.robot_id=? AND a.stage='evaluation' ORDER BY a.created_at DESC LIMIT ?",
                (robot_id, limit),
            ).fetchall()
        return sorted(datetime.fromisoformat(r[0]) for r in rows)

    def robot_ids(self) -> list[str]:
        """Every robot id some run was submitted to, sorted."""
        with self.engine.reading() as db:
            rows = db.execute("SELECT DISTINCT robot_id FROM runs ORDER BY 1").fetchall()
        return [r[0] for r in rows]

    def run_ids(
        self,
        *,
        limit: int = 50,
        robot_id: str | None = None,
        tags: dict[str, str] | None = None,
        newest_first: bool = True,
    ) -> list[str]:
        """Run ids, filtered by robot and tags."""
        sql, args = "SELECT run_id, tags FROM runs", []
        if robot_id is not None:
            sql, args = sql + " WHERE robot_id=?", [robot_id]
        sql += " ORDER BY created_at " + ("DESC" if newest_first else "ASC") + ", run_id"
        with self.engine.reading() as db:
            rows = db.execute(sql, args).fetchall()
        wanted = tags or {}
        out = [r[0] for r in rows if all(json.loads(r[1]).get(k) == v for k, v in wanted.items())]
        return out[:limit]

    # --- artifacts ----------------------------------------------------------------------
    def commit(self, commit: ArtifactCommit) -> tuple[Artifact, bool]:
        """Commit a new version; a repeat of (inputs, feedback) returns the existing one.

        Returns (artifact, created).
        """
        if commit.stage == "request":
            raise ValidationFailedError("the request stage is created by task submission only")
        with self.transaction(commit.run_id) as db:
            self._check_commit(db, commit)
            key = _dedupe_key(commit)
            row = db.execute(
                "SELECT version FROM artifacts WHERE run_id=? AND stage=? AND dedupe_key=?",
                (commit.run_id, commit.stage, key),
            ).fetchone()
            if row is not None:
                return self._read(db, commit.run_id, commit.stage, row[0]), False
            return self._insert_artifact(db, commit, utc_now()), True

    def _check_commit(self, db: Connection, commit: ArtifactCommit) -> None:
        if db.execute("SELECT 1 FROM runs WHERE run_id=?", (commit.run_id,)).fetchone() is None:
            raise NotFoundError(f"unknown run {commit.run_id!r}")
        latest = self._latest_versions(db, commit.run_id)
        for stage, version in commit.inputs.items():
            if latest.get(stage, 0) < version:
                raise ValidationFailedError(
                    f"input {stage} v{version} of run {commit.run_id} does not exist "
                    f"(latest: {latest.get(stage, 'none')})"
                )

    def _insert_artifact(self, db: Connection, commit: ArtifactCommit, now: datetime) -> Artifact:
        row = db.execute(
            "SELECT COALESCE(MAX(version), 0) FROM artifacts WHERE run_id=? AND stage=?",
            (commit.run_id, commit.stage),
        ).fetchone()
        version = row[0] + 1
        packed = codec.pack(commit.content)
        content, digest = self._content_row(db, packed, now)
        db.execute(
            "INSERT INTO artifacts (run_id, stage, version, inputs, feedback_id, dedupe_key, "
            "provenance, content, created_at, reground, content_digest) "
            "VALUES (?,?,?,?,?,?,?,?,?,?,?)",
            (
                commit.run_id,
                commit.stage,
                version,
                canonical_inputs(commit.inputs),
                commit.feedback_id,
                _dedupe_key(commit),
                _pack(commit.provenance),
                content,
                now.isoformat(),
                _mark_text(commit.reground),
                digest,
            ),
        )
        return Artifact(
            run_id=commit.run_id,
            stage=commit.stage,
            version=version,
            inputs=commit.inputs,
            feedback_id=commit.feedback_id,
            provenance=commit.provenance,
            created_at=now,
            content=commit.content,
            reground=commit.reground,
            content_digest=digest,
            content_bytes=len(packed),
        )

    @staticmethod
    def _content_row(db: Connection, packed: bytes, now: datetime) -> tuple[bytes, str | None]:
        """(the artifact row's content, its blob's digest): a large content is written to
        ``blobs`` once (a blob already there is kept) and the row's own content is empty."""
        if len(packed) < BLOB_MIN_BYTES:
            return packed, None
        digest = hashlib.sha256(packed).hexdigest()
        db.execute(
            "INSERT INTO blobs (digest, body, created_at) VALUES (?,?,?) "
            "ON CONFLICT (digest) DO NOTHING",
            (digest, packed, now.isoformat()),
        )
        return b"", digest

    def read(self, run_id: str, stage: Stage, version: int | None = None) -> Artifact:
        """One artifact; the latest version when ``version`` is None (never one made while
        a program ran: see :class:`~common.contracts.artifact.RegroundMark`)."""
        with self.engine.reading() as db:
            return self._read(db, run_id, stage, version)

    def _read(self, db: Connection, run_id: str, stage: Stage, version: int | None) -> Artifact:
        if version is None:
            row = db.execute(
                "SELECT MAX(version) FROM artifacts WHERE run_id=? AND stage=? "
                "AND reground IS NULL",
                (run_id, stage),
            ).fetchone()
            version = row[0] if row else None
            if version is None:
                self._raise_missing(db, run_id, stage)
        row = db.execute(
            "SELECT a.inputs, a.feedback_id, a.provenance, COALESCE(b.body, a.content), "
            "a.created_at, a.reground, a.content_digest FROM artifacts a "
            "LEFT JOIN blobs b ON b.digest = a.content_digest "
            "WHERE a.run_id=? AND a.stage=? AND a.version=?",
            (run_id, stage, version),
        ).fetchone()
        if row is None:
            self._raise_missing(db, run_id, stage, version)
        content = codec.unpack(row[3])
        return Artifact.model_validate(
            {
                "run_id": run_id,
                "stage": stage,
                "version": version,
                "inputs": json.loads(row[0]),
                "feedback_id": row[1],
                "provenance": codec.unpack(row[2]),
                "created_at": datetime.fromisoformat(row[4]),
                "content": content,
                "reground": _mark(row[5]),
                "content_digest": row[6],
                "content_bytes": len(row[3]),
            }
        )

    def _raise_missing(
        self, db: Connection, run_id: str, stage: Stage, version: int | None = None
    ) -> None:
        if db.execute("SELECT 1 FROM runs WHERE run_id=?", (run_id,)).fetchone() is None:
            raise NotFoundError(f"unknown run {run_id!r}", hint="list runs with 'gta2 runs'")
        present = [
            r[0]
            for r in db.execute("SELECT DISTINCT stage FROM artifacts WHERE run_id=?", (run_id,))
        ]
        what = f"{stage} v{version}" if version else stage
        raise NotFoundError(f"run {run_id} has no {what} yet" + did_you_mean(stage, present))

    def headers(self, run_id: str) -> list[ArtifactHeader]:
        """Every artifact header of a run, in pipeline then version order."""
        with self.engine.reading() as db:
            rows = db.execute(
                "SELECT a.stage, a.version, a.inputs, a.feedback_id, a.provenance, a.created_at, "
                "a.reground, a.content_digest, COALESCE(LENGTH(b.body), LENGTH(a.content)) "
                "FROM artifacts a LEFT JOIN blobs b ON b.digest = a.content_digest "
                "WHERE a.run_id=?",
                (run_id,),
            ).fetchall()
        headers = [
            ArtifactHeader(
                run_id=run_id,
                stage=r[0],
                version=r[1],
                inputs=json.loads(r[2]),
                feedback_id=r[3],
                provenance=_unpack(r[4], Provenance),
                created_at=datetime.fromisoformat(r[5]),
                reground=_mark(r[6]),
                content_digest=r[7],
                content_bytes=r[8],
            )
            for r in rows
        ]
        return sorted(headers, key=lambda h: (STAGES.index(h.stage), h.version))

    def latest_versions(self, run_id: str) -> dict[str, int]:
        """Stage → latest version for a run."""
        with self.engine.reading() as db:
            return self._latest_versions(db, run_id)

    @staticmethod
    def _latest_versions(db: Connection, run_id: str) -> dict[str, int]:
        rows = db.execute(
            "SELECT stage, MAX(version) FROM artifacts WHERE run_id=? GROUP BY stage", (run_id,)
        ).fetchall()
        return {stage: version for stage, version in rows}

    # --- errors and feedback ------------------------------------------------------------
    def add_error(self, record: ErrorRecord) -> ErrorRecord:
        """Store a stage failure; returns it with its id."""
        with self.transaction(record.run_id) as db:
            if db.execute("SELECT 1 FROM runs WHERE run_id=?", (record.run_id,)).fetchone() is None:
                raise NotFoundError(f"unknown run {record.run_id!r}")
            error_id = db.execute(
                "INSERT INTO errors (run_id, stage, inputs, feedback_id, body, created_at) "
                "VALUES (?,?,?,?,?,?) RETURNING id",
                (
                    record.run_id,
                    record.stage,
                    canonical_inputs(record.inputs),
                    record.feedback_id,
                    _pack(record),
                    record.created_at.isoformat(),
                ),
            ).fetchone()[0]
        return record.model_copy(update={"id": error_id})

    def errors(self, run_id: str) -> list[ErrorRecord]:
        """A run's error records, oldest first."""
        with self.engine.reading() as db:
            rows = db.execute(
                "SELECT id, body FROM errors WHERE run_id=? ORDER BY id", (run_id,)
            ).fetchall()
        return [_unpack(body, ErrorRecord).model_copy(update={"id": rid}) for rid, body in rows]

    def add_feedback(self, feedback: Feedback) -> Feedback:
        """Store feedback with a new id; the stage must have an artifact or an error."""
        with self.transaction(feedback.run_id) as db:
            if (
                db.execute("SELECT 1 FROM runs WHERE run_id=?", (feedback.run_id,)).fetchone()
                is None
            ):
                raise NotFoundError(f"unknown run {feedback.run_id!r}")
            produced = {
                r[0]
                for r in db.execute(
                    "SELECT DISTINCT stage FROM artifacts WHERE run_id=? UNION "
                    "SELECT DISTINCT stage FROM errors WHERE run_id=?",
                    (feedback.run_id, feedback.run_id),
                )
            }
            if feedback.stage not in produced:
                raise ConflictError(
                    f"run {feedback.run_id} has no {feedback.stage} output yet to give feedback "
                    "on" + did_you_mean(feedback.stage, produced - {"request"}),
                    retryable=False,
                )
            stored = feedback.model_copy(
                update={"id": f"fb-{secrets.token_hex(4)}", "created_at": utc_now()}
            )
            db.execute(
                "INSERT INTO feedback (id, run_id, stage, body, created_at) VALUES (?,?,?,?,?)",
                (
                    stored.id,
                    stored.run_id,
                    stored.stage,
                    _pack(stored),
                    stored.created_at.isoformat(),
                ),
            )
        return stored

    def feedback(self, run_id: str) -> list[Feedback]:
        """A run's feedback, oldest first."""
        with self.engine.reading() as db:
            rows = db.execute(
                "SELECT body FROM feedback WHERE run_id=? ORDER BY seq", (run_id,)
            ).fetchall()
        return [_unpack(r[0], Feedback) for r in rows]

    # --- skills -------------------------------------------------------------------------
    def save_skill(self, skill: Skill, *, overwrite: bool) -> Skill:
        """Store a named skill; an existing name is a conflict unless ``overwrite``."""
        stored = skill.model_copy(update={"created_at": utc_now()})
        with self.transaction(f"skill:{skill.name}") as db:
            exists = db.execute("SELECT 1 FROM skills WHERE name=?", (skill.name,)).fetchone()
            if exists and not overwrite:
                raise ConflictError(
                    f"a skill named {skill.name!r} exists",
                    hint="choose another name or pass --overwrite",
                    retryable=False,
                )
            db.execute(
                "INSERT INTO skills (name, body, created_at, source_run) VALUES (?,?,?,?) "
                "ON CONFLICT (name) DO UPDATE SET body=excluded.body, "
                "created_at=excluded.created_at, source_run=excluded.source_run",
                (skill.name, _pack(stored), stored.created_at.isoformat(), skill.source_run),
            )
        return stored

    def skill(self, name: str) -> Skill:
        """A stored skill; an unknown name lists the stored ones."""
        with self.engine.reading() as db:
            row = db.execute("SELECT body FROM skills WHERE name=?", (name,)).fetchone()
            names = [r[0] for r in db.execute("SELECT name FROM skills")] if not row else []
        if row is None:
            raise NotFoundError(
                f"unknown skill {name!r}" + did_you_mean(name, names),
                hint="save one with 'gta2 skills save RUN NAME'",
            )
        return _unpack(row[0], Skill)

    def skills(self) -> list[Skill]:
        """Every stored skill, by name."""
        with self.engine.reading() as db:
            rows = db.execute("SELECT body FROM skills ORDER BY name").fetchall()
        return [_unpack(r[0], Skill) for r in rows]
