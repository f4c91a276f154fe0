"""The CI smoke variant of the benchmark: 2 tasks × 2 seeds through a private supervised
deployment over Zenoh, then a resumed re-run that skips every finished trial."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from clients.bench.trials import ResultLog

pytestmark = pytest.mark.slow


def bench(out, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "clients.cli.main",
            "bench",
            "--tasks",
            "ball_basket,close_drawer",
            "--seeds",
            "90-91",
            "--parallel",
            "2",
            "--out",
            str(out),
            *extra,
        ],
        capture_output=True,
        text=True,
        timeout=1200,
        check=False,
    )


def test_smoke_benchmark_runs_reports_and_resumes(tmp_path):
    out = tmp_path / "bench"
    first = bench(out)
    assert first.returncode == 0, first.stdout + first.stderr
    results = ResultLog(out / "trials.jsonl").load()
    assert sorted(results) == [
        f"task:realistic:{t}/{s}/0" for t in ("ball_basket", "close_drawer") for s in (90, 91)
    ]
    for result in results.values():
        assert result.rounds[0].status in ("completed", "error")
        assert result.submit_to_program_s is not None and result.submit_to_program_s > 0
        assert result.rounds[0].success or result.rounds[0].failure_stage
        if result.rounds[0].status == "completed":  # evaluated: the grounding was scored
            assert any(k.startswith("keypoint_error_m/") for k in result.grounding_error)
    report = json.loads((out / "report.json").read_text())
    assert {row["task"] for row in report["tasks"]} == {"ball_basket", "close_drawer"}
    assert (out / "success.png").stat().st_size > 10_000
    text = (out / "report.md").read_text()
    assert "| Ball → basket | 2 |" in text and "| realistic | keypoint | all |" in text

    again = bench(out)
    assert again.returncode == 0, again.stderr
    assert "4 trials (4 already done)" in again.stdout
    assert len((out / "trials.jsonl").read_text().splitlines()) == 4
