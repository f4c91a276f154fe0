"""``gta2 up --store postgres``: the deployment runs its own PostgreSQL server in the data
dir, the store serves from it, a task completes, and ``gta2 down`` stops the server."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import pytest

from common.contracts.artifact import TaskRequest
from common.contracts.messages import Empty, Health
from common.runtime.client import Gta2Client
from tests.e2e.conftest import gta2
from tests.support.deployment import Deployment, free_port, wait_for

pytestmark = pytest.mark.slow


def test_up_with_a_local_postgres_store_runs_a_task_and_down_stops_the_server():
    # not under pytest's 0700 tmp: as root, the server runs as the postgres user
    root = Path(tempfile.mkdtemp(prefix="gta2-up-postgres-"))
    root.chmod(0o755)
    deployment = Deployment(data_dir=root / "data")
    deployment.extra_env["GTA2_STORE__LOCAL_POSTGRES_PORT"] = str(free_port())
    cluster = deployment.data_dir / "postgres" / "cluster"
    try:
        up = gta2(deployment, "up", "--store", "postgres", "--timeout", "240", check=False)
        assert up.returncode == 0, up.stdout + up.stderr
        assert "store on PostgreSQL" in up.stdout and (cluster / "postmaster.pid").exists()
        with deployment.bus() as bus:
            health = wait_for(
                lambda: bus.request_all(bus.keys.health("store"), Empty(), Health),
                30,
                "the store's health",
            )[0]
            assert health.detail["backend"] == "postgres"
            client = Gta2Client(bus)
            run_id = client.submit(
                TaskRequest(instruction="Close the drawer", scene="close_drawer")
            )
            assert client.wait(run_id, timeout_s=600).run.status == "completed"
        assert not (deployment.data_dir / "store.sqlite3").exists()
    finally:
        down = gta2(deployment, "down", check=False)
        assert "stopped the local PostgreSQL store" in down.stdout
        assert not (cluster / "postmaster.pid").exists()
        shutil.rmtree(root, ignore_errors=True)
