"""The store's database layer and pending-work rules, on real SQLite files and PostgreSQL."""

from __future__ import annotations

import sqlite3
import threading

import pytest

from common.contracts import codec
from common.contracts.artifact import ErrorRecord, Feedback
from common.contracts.errors import ConflictError, NotFoundError, ValidationFailedError
from common.contracts.stages import STAGE_INPUTS
from common.runtime.store_client import wait_until
from services.store.db import BLOB_MIN_BYTES, SCHEMA_VERSION, StoreDB
from services.store.engines import WAL_BACKSTOP_PAGES, PostgresEngine, SqliteEngine
from services.store.pending import RunRecords, pending_item, run_status
from tests.support import samples


def commit(db, run_id, stage, inputs, content, feedback_id=None):
    artifact, _ = db.commit(samples.artifact_commit(run_id, stage, inputs, content, feedback_id))
    return artifact


def pending(db, run_id, stage):
    return pending_item(RunRecords.load(db, run_id), stage)


def advance_to_lifted_skill(db):
    run_id, _ = db.create_run(samples.request())
    for stage, content in samples.chain("lifted_skill"):
        commit(db, run_id, stage, dict.fromkeys(STAGE_INPUTS[stage], 1), content)
    return run_id


def test_schema_is_migrated_and_wal_is_on(sqlite_db):
    raw = sqlite3.connect(sqlite_db.engine.path)
    assert raw.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    assert raw.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_commit_then_read_latest_and_by_version(db):
    run_id, request_artifact = db.create_run(samples.request())
    assert request_artifact.version == 1
    observation = commit(db, run_id, "observation", {"request": 1}, samples.observation_sample())
    assert db.read(run_id, "observation") == observation
    assert db.read(run_id, "observation", 1).content == samples.observation_sample()
    assert db.read(run_id, "request").content == samples.request()


def test_version_bump_keeps_older_versions(db):
    run_id = advance_to_lifted_skill(db)
    first = commit(
        db,
        run_id,
        "parameters",
        dict.fromkeys(STAGE_INPUTS["parameters"], 1),
        samples.all_samples()["ParameterAssignment"],
    )
    feedback = db.add_feedback(Feedback(run_id=run_id, stage="parameters", text="higher"))
    changed = first.content.model_copy(deep=True)
    changed.values["hover_height"] = changed.values["hover_height"].model_copy(
        update={"value": 20.0}
    )
    second = commit(db, run_id, "parameters", first.inputs, changed, feedback.id)
    assert (first.version, second.version) == (1, 2)
    assert db.read(run_id, "parameters", 1).content.values["hover_height"].value == 10
    assert db.read(run_id, "parameters").content.values["hover_height"].value == 20
    assert [h.version for h in db.headers(run_id) if h.stage == "parameters"] == [1, 2]


def test_repeated_commit_is_idempotent(db):
    run_id, _ = db.create_run(samples.request())
    first = commit(db, run_id, "observation", {"request": 1}, samples.observation_sample())
    artifact, created = db.commit(
        samples.artifact_commit(run_id, "observation", {"request": 1}, samples.observation_sample())
    )
    assert not created and artifact.version == first.version == 1


def test_commit_checks_run_and_inputs(db):
    with pytest.raises(NotFoundError, match="unknown run 'nope'"):
        commit(db, "nope", "observation", {"request": 1}, samples.observation_sample())
    run_id, _ = db.create_run(samples.request())
    with pytest.raises(ValidationFailedError, match=r"input observation v1 .* does not exist"):
        commit(
            db, run_id, "decomposition", {"request": 1, "observation": 1}, samples.decomposition()
        )


def test_read_of_a_missing_stage_names_what_exists(db):
    run_id, _ = db.create_run(samples.request())
    with pytest.raises(NotFoundError, match="has no program yet; valid: request"):
        db.read(run_id, "program")


def test_pending_follows_inputs_staleness_feedback_and_errors(db):
    run_id, _ = db.create_run(samples.request())
    assert pending(db, run_id, "observation").inputs == {"request": 1}
    assert pending(db, run_id, "decomposition") is None  # no observation yet
    run_id = advance_to_lifted_skill(db)
    assert pending(db, run_id, "parameters").inputs == {
        "lifted_skill": 1,
        "observation": 1,
        "scene_facts": 1,
    }
    assert pending(db, run_id, "grounding") is not None
    assert pending(db, run_id, "program") is None
    assert pending(db, run_id, "decomposition") is None  # up to date

    # a failure blocks the same inputs from being retried automatically …
    db.add_error(
        ErrorRecord(
            run_id=run_id,
            stage="grounding",
            inputs={"lifted_skill": 1, "observation": 1},
            code="grounding",
            reason="unknown object",
        )
    )
    assert pending(db, run_id, "grounding") is None
    assert run_status(RunRecords.load(db, run_id)) == "running"  # parameters still pending
    # … until someone asks for a retry
    retry = db.add_feedback(Feedback(run_id=run_id, stage="grounding", retry=True))
    item = pending(db, run_id, "grounding")
    assert item is not None and item.feedback.id == retry.id

    # a new lifted skill makes parameters stale once they exist
    commit(
        db,
        run_id,
        "parameters",
        dict.fromkeys(STAGE_INPUTS["parameters"], 1),
        samples.all_samples()["ParameterAssignment"],
    )
    assert pending(db, run_id, "parameters") is None
    feedback = db.add_feedback(Feedback(run_id=run_id, stage="lifted_skill", text="x"))
    commit(
        db,
        run_id,
        "lifted_skill",
        dict.fromkeys(STAGE_INPUTS["lifted_skill"], 1),
        samples.lifted_skill(),
        feedback.id,
    )
    assert pending(db, run_id, "parameters").inputs == {
        "lifted_skill": 2,
        "observation": 1,
        "scene_facts": 1,
    }


def test_a_stage_waits_for_an_input_that_is_due_to_be_recomputed(db):
    """After a new lifted skill, new parameters may arrive before the grounding of that skill:
    the program waits for the grounding instead of compiling the new parameters against the
    old skill's grounding (and compiling again when it comes)."""
    run_id = advance_to_lifted_skill(db)
    skill_inputs = {"lifted_skill": 1, "observation": 1}
    parameters = samples.all_samples()["ParameterAssignment"]
    commit(db, run_id, "parameters", skill_inputs, parameters)
    commit(db, run_id, "grounding", skill_inputs, samples.grounding_sample())
    assert pending(db, run_id, "program") is not None
    feedback = db.add_feedback(Feedback(run_id=run_id, stage="lifted_skill", text="x"))
    inputs = {"decomposition": 1, "observation": 1}
    commit(db, run_id, "lifted_skill", inputs, samples.lifted_skill(), feedback.id)
    new_skill = {"lifted_skill": 2, "observation": 1}
    commit(db, run_id, "parameters", new_skill, parameters)
    assert pending(db, run_id, "grounding").inputs == new_skill
    assert pending(db, run_id, "program") is None  # the grounding is of lifted skill 1
    assert run_status(RunRecords.load(db, run_id)) == "running"
    commit(db, run_id, "grounding", new_skill, samples.grounding_sample())
    item = pending(db, run_id, "program")
    assert item is not None and item.inputs["grounding"] == 2 and item.inputs["parameters"] == 2


def test_a_reask_recorded_as_inline_feedback_is_never_work(db):
    run_id = advance_to_lifted_skill(db)
    assert pending(db, run_id, "lifted_skill") is None
    reask = Feedback(
        run_id=run_id, stage="lifted_skill", text="malformed JSON", origin="repair", inline=True
    )
    db.add_feedback(reask)
    assert pending(db, run_id, "lifted_skill") is None
    assert [f.inline for f in db.feedback(run_id)] == [True]
    with pytest.raises(ValueError, match="inline feedback is a repair's text"):
        Feedback(run_id=run_id, stage="lifted_skill", text="x", inline=True)


def test_feedback_needs_an_output_to_address(db):
    run_id, _ = db.create_run(samples.request())
    with pytest.raises(ConflictError, match="has no parameters output yet"):
        db.add_feedback(Feedback(run_id=run_id, stage="parameters", text="higher"))


def test_skills_save_get_list_and_conflict(db):
    saved = db.save_skill(samples.skill_sample(), overwrite=False)
    assert db.skill(saved.name).lifted_skill == samples.lifted_skill()
    assert [s.name for s in db.skills()] == ["ball-into-basket"]
    with pytest.raises(ConflictError, match="exists"):
        db.save_skill(samples.skill_sample(), overwrite=False)
    db.save_skill(samples.skill_sample(), overwrite=True)
    with pytest.raises(NotFoundError, match="valid: ball-into-basket"):
        db.skill("ball-in-basket")


def test_the_log_is_checkpointed_by_a_thread_of_its_own_not_by_commits(tmp_path):
    """With the checkpointer the database file takes a large observation's pages within a
    few rounds; without it they stay in the write-ahead log (the backstop is 64 MB away)."""
    path = tmp_path / "checkpointed.sqlite3"
    with_thread = StoreDB(SqliteEngine(path, checkpoint_every_s=0.05))
    plain = StoreDB(SqliteEngine(tmp_path / "plain.sqlite3", checkpoint_every_s=None))
    with plain.engine.reading() as raw:
        raw.execute(f"PRAGMA wal_autocheckpoint={WAL_BACKSTOP_PAGES}")  # as the other
    try:
        for store in (with_thread, plain):
            run_id, _ = store.create_run(samples.request())
            commit(
                store, run_id, "observation", {"request": 1}, samples.observation_sample(240, 320)
            )
        wait_until(lambda: path.stat().st_size > 500_000, timeout_s=10.0, what="a checkpoint")
        assert (tmp_path / "plain.sqlite3").stat().st_size < 100_000
    finally:
        with_thread.close()
        plain.close()
    assert not with_thread.engine._checkpointer.is_alive()


def test_two_stores_on_one_postgres_database_number_versions_without_gaps(postgres):
    """Two store instances commit to the same run at once: the advisory lock per run keeps
    every version unique and the numbering gapless, and each sees the other's commits."""
    dsn = postgres.database()
    first, second = StoreDB(PostgresEngine(dsn)), StoreDB(PostgresEngine(dsn))
    try:
        run_id, _ = first.create_run(samples.request())
        commit(second, run_id, "observation", {"request": 1}, samples.observation_sample())
        got: dict[str, list[int]] = {"first": [], "second": []}

        def load(name: str, store: StoreDB) -> None:
            for i in range(60):
                content = samples.decomposition().model_copy(update={"rationale": f"{name} {i}"})
                artifact = commit(
                    store,
                    run_id,
                    "decomposition",
                    {"request": 1, "observation": 1},
                    content,
                    feedback_id=f"{name}-{i}",
                )
                got[name].append(artifact.version)

        workers = [
            threading.Thread(target=load, args=(name, store))
            for name, store in (("first", first), ("second", second))
        ]
        for worker in workers:
            worker.start()
        for worker in workers:
            worker.join(timeout=120)
        assert sorted(got["first"] + got["second"]) == list(range(1, 121))
        assert [h.version for h in second.headers(run_id) if h.stage == "decomposition"] == list(
            range(1, 121)
        )
        assert first.read(run_id, "decomposition", got["second"][-1]).content.rationale == (
            "second 59"
        )
    finally:
        first.close()
        second.close()


def test_instances_that_start_together_on_an_empty_postgres_database_migrate_it_once(postgres):
    dsn = postgres.database()
    stores: list[StoreDB] = []
    errors: list[BaseException] = []

    def start() -> None:
        try:
            stores.append(StoreDB(PostgresEngine(dsn)))
        except BaseException as exc:  # surfaced by the assertion below
            errors.append(exc)

    starters = [threading.Thread(target=start) for _ in range(4)]
    for starter in starters:
        starter.start()
    for starter in starters:
        starter.join(timeout=60)
    try:
        assert not errors and len(stores) == 4
        run_id, _ = stores[0].create_run(samples.request())
        assert stores[3].run_info(run_id).request == samples.request()
    finally:
        for store in stores:
            store.close()


def test_a_large_content_is_kept_once_by_its_digest_and_reads_back_whole(db):
    big = samples.observation_sample(h=120, w=160)  # 134 KiB encoded
    small = samples.decomposition()
    runs = [db.create_run(samples.request())[0] for _ in range(2)]
    first, second = (commit(db, run_id, "observation", {"request": 1}, big) for run_id in runs)
    assert first.content_digest == second.content_digest is not None
    for run_id in runs:
        assert db.read(run_id, "observation").content == big
        header = next(h for h in db.headers(run_id) if h.stage == "observation")
        assert header.content_digest == first.content_digest
    kept = commit(db, runs[0], "decomposition", {"request": 1, "observation": 1}, small)
    assert kept.content_digest is None
    with db.engine.reading() as conn:
        blobs = conn.execute("SELECT digest, length(body) FROM blobs").fetchall()
        inline = conn.execute(
            "SELECT length(content) FROM artifacts WHERE stage='observation'"
        ).fetchall()
    assert [b[0] for b in blobs] == [first.content_digest] and blobs[0][1] >= BLOB_MIN_BYTES
    assert [r[0] for r in inline] == [0, 0]


def test_every_header_says_how_large_its_content_is_encoded(db):
    run_id = db.create_run(samples.request())[0]
    large = commit(
        db, run_id, "observation", {"request": 1}, samples.observation_sample(h=120, w=160)
    )
    small = commit(
        db, run_id, "decomposition", {"request": 1, "observation": 1}, samples.decomposition()
    )
    assert large.content_digest is not None and small.content_digest is None
    for artifact in (large, small):
        size = len(codec.pack(artifact.content))
        assert artifact.content_bytes == size
        assert db.read(run_id, artifact.stage).content_bytes == size
        header = next(h for h in db.headers(run_id) if h.stage == artifact.stage)
        assert header.content_bytes == size


def test_a_run_id_drawn_twice_in_one_second_is_drawn_again(db, monkeypatch):
    draws = iter(["aaaaaa", "aaaaaa", "bbbbbb"])
    monkeypatch.setattr("services.store.db.secrets.token_hex", lambda _n: next(draws))
    first, _ = db.create_run(samples.request())
    second, _ = db.create_run(samples.request())
    same_second = first[:15] == second[:15]  # YYYYmmdd-HHMMSS
    assert first.endswith("-aaaaaa") and second != first
    assert second.endswith("-bbbbbb") or not same_second
    assert db.run_info(second).request == samples.request()
