"""The CI smoke variant of the benchmark: 2 tasks × 2 seeds through a private supervised
deployment over Zenoh, then a resumed re-run that skips every finished trial."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from clients.bench.trials import ResultLog
from tests.support.deployment import wait_for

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


def test_a_bench_on_the_secured_bus_takes_part_as_an_operator(tmp_path):
    out = tmp_path / "secure"
    done = bench(out, "--secure", "--tasks", "ball_basket", "--seeds", "92", "--parallel", "1")
    assert done.returncode == 0, done.stdout + done.stderr
    [result] = ResultLog(out / "trials.jsonl").load().values()
    assert result.rounds[0].status in ("completed", "error")
    certs = out / "deployment" / "certs"
    assert (certs / "ca.pem").exists() and (certs / "operator.pem").exists()
    router_log = (out / "deployment" / "logs" / "router.log").read_text()
    assert "access_control" in router_log  # the router enforced the generated ACL


@pytest.mark.parametrize(
    ("sig", "status"),
    [(signal.SIGTERM, 130), (signal.SIGKILL, -signal.SIGKILL)],
    ids=["term", "kill"],
)
def test_a_bench_ended_by_a_signal_leaves_no_process_of_its_deployment(tmp_path, sig, status):
    """SIGTERM runs the bench's clean-up; SIGKILL runs none, and the kernel's parent-death
    signal ends supervisord, which ends its services."""
    out = tmp_path / "bench"
    pid_file = out / "deployment" / "supervisord.pid"
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "clients.cli.main",
            "bench",
            "--tasks",
            "ball_basket",
            "--seeds",
            "90-99",
            "--out",
            str(out),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        # the deployment is up once the progress bar shows (tqdm's \r ends a line here)
        assert process.stdout is not None
        for line in process.stdout:
            if "0/10 [" in line:
                break
        supervisord = int(pid_file.read_text())
        services = _children(supervisord)
        assert len(services) >= 8  # router, store, robot, agents, grounding, compiler, …
        process.send_signal(sig)
        assert process.wait(timeout=120) == status
    finally:
        process.kill()
    for pid in [supervisord, *services]:
        wait_for(lambda pid=pid: not _alive(pid), 60, f"process {pid} to exit")
    assert not pid_file.exists()


def _children(pid: int) -> list[int]:
    text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    return [int(p) for p in text.split()]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_the_one_success_protocol_calibrates_saves_the_skill_and_reuses_it(tmp_path):
    out = tmp_path / "one-success"
    done = bench(
        out, "--tasks", "ball_basket", "--seeds", "93-94", "--parallel", "1",
        "--protocol", "one-success",
    )  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    results = ResultLog(out / "trials.jsonl").load()
    calibration = results["calibration:realistic:ball_basket/92/0"]  # the seed before 93
    reused = sorted(k for k in results if k.startswith("one_success:"))
    if calibration.success_within(3):
        assert reused == [f"one_success:realistic:ball_basket/{s}/0" for s in (93, 94)]
    else:
        assert reused == []  # no skill to re-ground: the task's one-success is 0
    assert "task:realistic:ball_basket/93/0" in results  # the zero-shot runs beside
    text = (out / "report.md").read_text()
    assert "gta2 one-success" in text and "## One-Success calibration" in text
    refused = bench(
        tmp_path / "x", "--seeds", "93-94", "--calibrate", "94", "--protocol", "one-success"
    )
    assert refused.returncode == 2 and "is one of --seeds" in refused.stdout
