"""Artifacts made while a program runs (re-observations, their groundings and programs):
lineage in the store, never a stage's latest version, on real SQLite files."""

from __future__ import annotations

import sqlite3

from common.contracts import codec
from common.contracts.artifact import Feedback, Provenance, RegroundMark, utc_now
from common.contracts.stages import STAGE_INPUTS
from services.store.db import SCHEMA_VERSION, StoreDB
from services.store.engines import SCHEMA, SqliteEngine
from services.store.pending import RunRecords, pending_item, run_status
from tests.support import samples


def commit(db, run_id, stage, inputs, content, mark=None):
    request = samples.artifact_commit(run_id, stage, inputs, content)
    artifact, _ = db.commit(request.model_copy(update={"reground": mark}))
    return artifact


def executed_run(db) -> str:
    """A run with version 1 of every stage through the program (its execution is "e1")."""
    run_id, _ = db.create_run(samples.request())
    for stage, content in samples.chain("program"):
        commit(db, run_id, stage, dict.fromkeys(STAGE_INPUTS[stage], 1), content)
    return run_id


def reground(db, run_id, point: int):
    """One re-observation point of the execution of program v1: observation, grounding,
    program, each marked."""
    mark = RegroundMark(execution="e1", program=1, point=point, step=point)
    observation = commit(
        db, run_id, "observation", {"request": 1}, samples.observation_sample(), mark
    )
    grounding = commit(
        db,
        run_id,
        "grounding",
        {"lifted_skill": 1, "observation": observation.version},
        samples.grounding_sample(),
        mark,
    )
    program = commit(
        db,
        run_id,
        "program",
        {"lifted_skill": 1, "parameters": 1, "grounding": grounding.version},
        samples.program_sample(),
        mark,
    )
    return observation, grounding, program


def test_regrounded_versions_keep_lineage_but_are_never_the_latest(db):
    run_id = executed_run(db)
    first = [reground(db, run_id, point) for point in (1, 2)]
    (observation, grounding, program) = first[1]
    assert (observation.version, grounding.version, program.version) == (3, 3, 3)
    assert grounding.inputs["observation"] == observation.version
    assert program.inputs["grounding"] == grounding.version
    assert db.read(run_id, "program", 3).reground == RegroundMark(
        execution="e1", program=1, point=2, step=2
    )
    for stage in ("observation", "grounding", "program"):
        assert db.read(run_id, stage).version == 1, stage
    marked = [h for h in db.headers(run_id) if h.reground is not None]
    assert len(marked) == 6
    assert {h.reground.point for h in marked if h.stage == "program"} == {1, 2}


def test_regrounded_versions_make_nothing_pending(db):
    run_id = executed_run(db)
    reground(db, run_id, 1)
    records = RunRecords.load(db, run_id)
    assert pending_item(records, "execution") is not None  # program v1 has not run yet here
    for stage in ("decomposition", "lifted_skill", "parameters", "grounding", "program"):
        assert pending_item(records, stage) is None, stage
    commit(db, run_id, "execution", {"program": 1}, samples.all_samples()["Execution"])
    commit(db, run_id, "evaluation", {"execution": 1}, samples.all_samples()["Evaluation"])
    reground(db, run_id, 2)  # committed late: still nothing to do
    records = RunRecords.load(db, run_id)
    assert all(pending_item(records, stage) is None for stage in ("execution", "grounding"))
    assert run_status(records) == "completed"


def test_feedback_after_regrounding_starts_from_the_chain_before_the_execution(db):
    run_id = executed_run(db)
    reground(db, run_id, 1)
    db.add_feedback(Feedback(run_id=run_id, stage="grounding", retry=True))
    work = pending_item(RunRecords.load(db, run_id), "grounding")
    assert work is not None
    assert work.inputs == {"lifted_skill": 1, "observation": 1}


def test_two_points_with_the_same_inputs_are_two_versions_and_a_repeat_is_one(db):
    run_id = executed_run(db)
    mark = RegroundMark(execution="e1", program=1, point=1, step=1)
    content = samples.observation_sample()
    one = commit(db, run_id, "observation", {"request": 1}, content, mark)
    again = commit(db, run_id, "observation", {"request": 1}, content, mark)
    other = commit(
        db, run_id, "observation", {"request": 1}, content, mark.model_copy(update={"point": 2})
    )
    assert one.version == again.version == 2
    assert other.version == 3


def test_a_store_file_of_the_first_schema_is_migrated_and_keeps_its_artifacts(tmp_path):
    path = tmp_path / "old.sqlite3"
    raw = sqlite3.connect(path)
    raw.executescript(SCHEMA[0].format(**SqliteEngine.types))
    raw.execute("PRAGMA user_version=1")
    # an observation written inline, as the first schema kept every content
    large = samples.observation_sample(h=120, w=160)
    raw.execute(
        "INSERT INTO runs (run_id, created_at, robot_id, request) VALUES ('old', ?, 'sim0', ?)",
        (utc_now().isoformat(), codec.pack(samples.request())),
    )
    raw.execute(
        "INSERT INTO artifacts (run_id, stage, version, inputs, dedupe_key, provenance, "
        "content, created_at) VALUES ('old', 'observation', 1, '{}', '|', ?, ?, ?)",
        (codec.pack(Provenance(producer="sim")), codec.pack(large), utc_now().isoformat()),
    )
    raw.commit()
    raw.close()
    with_old_schema = StoreDB(SqliteEngine(path))
    try:
        run_id = executed_run(with_old_schema)
        reground(with_old_schema, run_id, 1)
        assert with_old_schema.read(run_id, "program").version == 1
        version = sqlite3.connect(path).execute("PRAGMA user_version").fetchone()[0]
        assert version == SCHEMA_VERSION == 3
        kept = with_old_schema.read("old", "observation")
        assert kept.content == large and kept.content_digest is None
    finally:
        with_old_schema.close()
