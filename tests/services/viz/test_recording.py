"""The recording of a run, written from its records and read back with rerun's reader."""

from __future__ import annotations

import numpy as np
import pytest
import rerun as rr

from common.contracts.grounding import Grounding
from common.contracts.messages import TelemetryBatch
from common.contracts.outcome import Evaluation, Execution
from common.runtime.recordings import is_stale, newest_record_ns, recording_path
from services.viz import entities as ent
from services.viz.recording import RunLogger, write_recording
from services.viz.scene import depth_to_points, project_to_image
from tests.services.viz.builders import (
    BALL,
    RUN_ID,
    RunBuilder,
    full_run,
    rows_of,
    table_observation,
)
from tests.services.viz.readback import CountingStream, blueprint_fields, p, read
from tests.support import samples

LABEL = "approach/0:PosAlign"  # the controller label of samples.trajectory()

REQUIRED = [
    ent.CAMERA,
    ent.RGB,
    ent.DEPTH,
    ent.SEGMENTATION,
    ent.POINTS,
    ent.OBJECTS,
    ent.keypoint("ball_body_center"),
    ent.image_keypoint("ball_body_center"),
    ent.axis("surface_normal(ball_body_center)"),
    ent.axis("world_z"),
    ent.TCP,
    ent.TCP_TRAJECTORY,
    ent.CAPTURE_TCP,
    *(f"{root}/{a}" for root in (ent.FORCE_MEASURED, ent.FORCE_COMMANDED) for a in "xyz"),
    ent.STEP,
    ent.STEP_EVENTS,
    ent.GRIPPER_WIDTH,
    ent.controller_error(LABEL),
    ent.RUN,
    ent.EVALUATION,
    ent.SUCCESS,
    ent.stage_errors("grounding"),
    *(
        ent.stage_document(stage, 1)
        for stage in (
            "request",
            "observation",
            "scene_facts",
            "decomposition",
            "lifted_skill",
            "grounding",
            "parameters",
            "program",
            "execution",
            "evaluation",
        )
    ),
    *(
        ent.stage_document(stage, 2)
        for stage in ("parameters", "program", "execution", "evaluation")
    ),
]


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    directory = tmp_path_factory.mktemp("recordings")
    return write_recording(full_run().record(), directory), directory


def test_recording_holds_every_entity_of_the_run(written):
    path, directory = written
    assert path == recording_path(directory, RUN_ID) and path.name == f"{RUN_ID}.rrd"
    back = read(path)
    assert (back.application_id, back.recording_id) == ("gta2", RUN_ID)
    assert back.blueprints == 1
    missing = sorted(p(e) for e in REQUIRED if p(e) not in back.entities)
    assert not missing, f"missing entities: {missing}"
    assert not list(directory.glob(".*")), "a partial file was left behind"


def test_each_version_has_its_own_document_naming_its_feedback(written):
    back = read(written[0])
    first = back.text(p(ent.stage_document("parameters", 1)))
    second = back.text(p(ent.stage_document("parameters", 2)))
    assert "hover_height=10.0 cm" in first and "no feedback" in first
    assert "hover_height=20.0 cm" in second
    assert 'fb-1 to parameters (text): "lift the ball higher before moving"' in second
    assert "unknown object 'mug'" in back.text(p(ent.stage_errors("grounding")))
    assert "SUCCESS" in back.text(p(ent.EVALUATION))
    assert "fb-1" in back.text(p(ent.RUN)) and "parameters v2" in back.text(p(ent.RUN))


def test_blueprint_lays_out_every_document_and_the_latest_execution(written):
    fields = blueprint_fields(written[0])
    origins = set(fields["ViewBlueprint:space_origin"])
    documents = {e for e in REQUIRED if e.startswith(ent.STAGES)}
    assert documents | {ent.RUN, ent.EVALUATION, ent.CAMERA, "/"} <= origins
    assert {
        "scene (base frame)",
        "camera + keypoints",
        "depth",
        "segmentation",
        "force (N)",
        "controller errors",
        "parameters v2",
    } <= set(fields["ViewBlueprint:display_name"])
    assert fields["TimePanelBlueprint:timeline"] == [ent.timeline(2)]
    eye = [c for c in fields if c.startswith("EyeControls3D:")]
    assert eye, "the 3D view opens framed on the workspace"


def test_each_execution_has_its_own_robot_time_timeline(written):
    back = read(written[0])
    force = back.temporal_chunks(p(f"{ent.FORCE_MEASURED}/z"))
    assert sorted(t for c in force for t in c.timeline_names) == [ent.timeline(1), ent.timeline(2)]
    assert back.rows(p(f"{ent.FORCE_MEASURED}/z"), static=False) == 2 * 50
    success = back.values(p(ent.SUCCESS), "Scalars:scalars")
    assert sorted(v[0] for v in success if v) == [0.0, 1.0]  # v1 failed, v2 succeeded


def test_trajectory_log_calls_do_not_grow_with_the_samples(tmp_path):
    counts = {}
    for n in (10, 4000):
        back = read(write_recording(full_run(n).record(), tmp_path / str(n)))
        execution_entities = sorted(
            e for e in back.entities if e.startswith(("/execution", "/robot"))
        )
        counts[n] = {e: len(back.temporal_chunks(e)) for e in execution_entities}
        assert back.rows(p(ent.TCP), static=False) == 2 * n
        assert back.rows(p(ent.controller_error(LABEL)), static=False) == 2 * n
    assert counts[10] == counts[4000]
    arm = {e: chunks for e, chunks in counts[4000].items() if e.startswith(p(ent.ARM))}
    assert arm and set(arm.values()) == {4}  # per execution version: its shape, its poses
    others = {e: chunks for e, chunks in counts[4000].items() if e not in arm}
    assert max(others.values()) == 2  # one bulk send per execution version


def test_log_calls_do_not_depend_on_the_number_of_samples(tmp_path):
    calls = {}
    for n in (10, 4000):
        rec = rr.RecordingStream("gta2", recording_id=f"count-{n}")
        rec.set_sinks(rr.FileSink(tmp_path / f"{n}.rrd"))
        counting = CountingStream(rec)
        RunLogger(counting).update(full_run(n).record())
        calls[n] = counting.calls
        with rec:
            pass
    assert calls[10] == calls[4000] < 150


def test_point_cloud_is_the_table_seen_in_the_base_frame():
    obs = table_observation()
    points, colours, classes = depth_to_points(obs, max_points=5000)
    assert 1000 < len(points) <= 5000
    np.testing.assert_allclose(points[:, 2], 0.0, atol=1e-5)  # the table plane z = 0
    ball = classes == 2  # segment 1 → class 2
    assert ball.any() and np.all(colours[ball] == (230, 40, 40))
    assert np.all(np.linalg.norm(points[ball, :2] - BALL[:2], axis=1) < 0.045)


def test_keypoints_project_onto_their_pixels():
    obs = table_observation()
    on_table = np.array([[0.5, 0.1, 0.0], [0.3, -0.2, 0.0]])
    pixels, in_front = project_to_image(on_table, obs)
    assert in_front.all()
    u, v = np.round(pixels).astype(int).T
    points, _, _ = depth_to_points(obs, max_points=obs.depth_m.size)
    grid = points.reshape(obs.intrinsics.height, obs.intrinsics.width, 3)
    np.testing.assert_allclose(grid[v, u], on_table, atol=0.01)
    behind = project_to_image(np.array([[2.0, 0.0, 1.0]]), obs)[1]
    assert not behind.any()


def test_staleness_follows_the_newest_record(tmp_path):
    run = full_run()
    assert is_stale(run.record().detail, tmp_path)
    path = write_recording(run.record(), tmp_path)
    assert path.stat().st_mtime_ns == newest_record_ns(run.record().detail)
    assert not is_stale(run.record().detail, tmp_path)
    run.fail("program", "workspace box exceeded at z = 1.4 m")
    assert is_stale(run.record().detail, tmp_path)


def test_live_logger_sends_what_is_new_once(tmp_path):
    n = 40
    run = full_run(n)
    record = run.record()
    out = tmp_path / "live.rrd"
    rec = rr.RecordingStream("gta2", recording_id=RUN_ID)
    rec.set_sinks(rr.FileSink(out))
    logger = RunLogger(rec)
    for start in range(0, n // 2, 10):  # the first half of execution v2 arrives live
        batch = rows_of(samples.trajectory(n), start, start + 10)
        logger.telemetry(
            TelemetryBatch(run_id=RUN_ID, attempt=2, step_names=["a", "b"], samples=batch)
        )
    assert logger.update(record) is True
    assert logger.update(record) is False  # nothing new: nothing sent again
    with rec:
        pass
    back = read(out)
    # v1 from its artifact; v2 half from telemetry and the rest from its artifact, no repeats
    assert back.rows(p(f"{ent.FORCE_MEASURED}/x"), static=False) == 2 * n
    times = [
        t
        for c in back.temporal_chunks(p(ent.TCP))
        if ent.timeline(2) in c.timeline_names
        for t in c.to_record_batch().column(ent.timeline(2)).to_pylist()
    ]
    assert len(times) == len(set(times)) == n
    events = back.values(p(ent.STEP_EVENTS), "TextLog:text")
    assert len(events) == 2 * 2  # each execution names its two steps once
    assert back.rows(p(ent.stage_document("parameters", 2)), static=True) == 1


def test_a_sparse_run_still_gets_a_recording(tmp_path):
    run = RunBuilder("run-sparse")
    blind = table_observation()
    blind.depth_m[:] = 0.0  # no depth return anywhere
    run.add("observation", blind, {"request": 1})
    run.add("grounding", Grounding(), {"observation": 1})
    run.add("execution", Execution(status="failed", robot_id="sim0", reason="robot lost"), {})
    run.add("evaluation", Evaluation(success=False, predicate="ball in basket"), {"execution": 1})
    back = read(write_recording(run.record(), tmp_path))
    assert {p(ent.RGB), p(ent.POINTS), p(ent.SUCCESS)} <= back.entities
    assert p(ent.TCP) not in back.entities  # no samples, no TCP track
    assert "robot lost" in back.text(p(ent.stage_document("execution", 1)))
