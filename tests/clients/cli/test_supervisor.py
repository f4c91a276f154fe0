"""`gta2 up` / `status` / `down` with the real supervisord, and restart after kill -9."""

from __future__ import annotations

import os
import re
import signal

import pytest

from clients.cli import supervisor
from tests.support.deployment import Deployment, wait_for


def alive_instances(deployment: Deployment, service: str) -> list[str]:
    with deployment.bus() as bus:
        return bus.alive(bus.keys.alive_instances(service))


@pytest.mark.slow
def test_up_status_restart_after_kill_and_down(tmp_path):
    deployment = Deployment(data_dir=tmp_path / "data")
    programs = supervisor.program_names()
    try:
        up = deployment.cli("up", "--timeout", "180")
        assert up.returncode == 0, up.stderr + up.stdout
        status = deployment.cli("status")
        assert status.returncode == 0, status.stderr
        for program in programs:
            assert re.search(rf"^{program}\s+yes\s+RUNNING", status.stdout, re.M), status.stdout

        before = wait_for(lambda: alive_instances(deployment, "store"), 30, "the store's token")
        assert len(before) == 1
        pid = int(before[0].rsplit("-", 1)[1])
        os.kill(pid, signal.SIGKILL)
        after = wait_for(
            lambda: [k for k in alive_instances(deployment, "store") if k not in before],
            60,
            "a restarted store instance",
        )
        assert int(after[0].rsplit("-", 1)[1]) != pid
    finally:
        down = deployment.cli("down")
    assert down.returncode == 0 and "stopped" in down.stdout
    assert not supervisor.is_running(deployment.settings())
    assert wait_for(
        lambda: not any(alive_instances(deployment, p) for p in programs),
        30,
        "every liveliness token to disappear",
    )
