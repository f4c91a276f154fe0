"""Where a run's time went, from constructed headers: each part is the difference it names."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

import pytest

from common.contracts.artifact import ArtifactHeader, Provenance, StageTiming
from common.lib.timing import first_times, median_times, run_times, timing_table

T0 = datetime(2026, 12, 22, 12, 0, 0, tzinfo=UTC)


def at(ms: float) -> datetime:
    return T0 + timedelta(milliseconds=ms)


def header(stage, version, created_ms, inputs=None, timing=None) -> ArtifactHeader:
    return ArtifactHeader(
        run_id="r",
        stage=stage,
        version=version,
        inputs=inputs or {},
        provenance=Provenance(producer="test", timing=timing),
        created_at=at(created_ms),
    )


def timed(started_ms, read_ms, compute_ms, sent_ms) -> StageTiming:
    return StageTiming(
        started_at=at(started_ms),
        read_s=read_ms / 1000,
        compute_s=compute_ms / 1000,
        sent_at=at(sent_ms),
    )


RUN = [
    header("request", 1, 0),
    header("observation", 1, 100, {"request": 1}, timed(10, 0, 80, 92)),
    # the decomposition waits for the observation (created at 100), not for the request
    header("decomposition", 1, 190, {"request": 1, "observation": 1}, timed(130, 20, 30, 185)),
    header("decomposition", 2, 400, {"request": 1, "observation": 1}, timed(300, 5, 50, 390)),
]


def test_each_part_is_the_interval_it_names():
    rows = {(r.stage, r.version): r for r in run_times(reversed(RUN))}  # any order in
    request, observation, decomposition = (
        rows["request", 1],
        rows["observation", 1],
        rows["decomposition", 1],
    )
    assert request.total_s is None and request.at_s == 0.0
    assert observation.waited_s == pytest.approx(0.010)
    assert observation.commit_s == pytest.approx(0.008)
    assert decomposition.waited_s == pytest.approx(0.030)  # 130 − the observation's 100
    assert decomposition.read_s == pytest.approx(0.020)
    assert decomposition.compute_s == pytest.approx(0.030)
    assert decomposition.commit_s == pytest.approx(0.005)
    assert decomposition.at_s == pytest.approx(0.190)


def test_the_table_shows_milliseconds_and_dashes_where_nothing_was_recorded():
    table = timing_table(run_times(RUN))
    assert table[2] == "| request v1 | 0 | – | – | – | – |"
    assert table[4] == "| decomposition v1 | 190 | 30 | 20 | 30 | 5 |"


def test_first_times_keep_the_zero_shot_chain_and_medians_combine_runs():
    first = first_times(RUN)
    assert set(first) == {"observation", "decomposition"}  # version 2 and the request left out
    assert first["decomposition"]["compute_s"] == pytest.approx(0.030)
    other = {"decomposition": dict(first["decomposition"], compute_s=0.050)}
    third = {"decomposition": dict(first["decomposition"], compute_s=0.070)}
    medians = median_times([first, other, third])
    assert medians["decomposition"]["compute_s"] == pytest.approx(0.050)
    assert medians["observation"]["compute_s"] == pytest.approx(0.080)
