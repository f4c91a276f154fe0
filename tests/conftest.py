"""Shared fixtures: private deployments with real processes on loopback."""

from __future__ import annotations

import os
import shutil
import signal
import tempfile
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    # A suite started in the background of a non-interactive shell inherits SIGINT ignored,
    # and so would every process it starts: the servers the tests stop with SIGINT (the rerun
    # viewer) would never stop. Python's own handler is reset to the default across exec.
    signal.signal(signal.SIGINT, signal.default_int_handler)

from clients.cli.local_postgres import PostgresServer
from tests.common.lib.providers.dialects import DIALECTS, Dialect
from tests.common.lib.providers.fake_api import FakeApi
from tests.support.deployment import Deployment, free_port, wait_alive

LOG_TAIL_LINES = 40
"""Lines of each service log shown with a failed test."""


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item, call):
    """Attach the tail of every service log of a failed test's deployment to its report."""
    report = yield
    dep = getattr(item, "_gta2_deployment", None)
    if dep is not None and report.failed:
        for process in dep.processes:
            tail = "\n".join(process.log().splitlines()[-LOG_TAIL_LINES:])
            report.sections.append((f"service log {process.log_path.name}", tail))
    return report


@pytest.fixture
def deployment(tmp_path, request):
    """A router process on a private port; start more services with ``deployment.start``."""
    dep = Deployment(data_dir=tmp_path / "data")
    request.node._gta2_deployment = dep
    router = dep.start("router")
    try:
        with dep.bus("fixture") as bus:
            wait_alive(bus, "router", timeout_s=30)
        yield dep
    finally:
        dep.stop_all()
        if router.alive():
            router.kill()


@pytest.fixture
def store(deployment):
    """The store service of ``deployment``, alive."""
    return deployment.start_alive("store")


@pytest.fixture(params=DIALECTS, ids=lambda d: d.name)
def dialect(request, monkeypatch) -> Dialect:
    """Each chat API dialect (Anthropic, OpenAI-compatible, Gemini), with a test API key set."""
    monkeypatch.setenv(request.param.key_variable, "sk-test-key")
    return request.param


@pytest.fixture
def api(dialect):
    """A local HTTP server that speaks ``dialect``'s API."""
    with FakeApi(dialect.path) as server:
        yield server


@pytest.fixture(scope="session")
def postgres():
    """A PostgreSQL server of the session (a cluster in a temporary directory)."""
    root = Path(tempfile.mkdtemp(prefix="gta2-postgres-"))  # not under pytest's 0700 tmp
    server = PostgresServer(root, free_port()).start()
    try:
        yield server
    finally:
        server.stop("immediate")
        shutil.rmtree(root, ignore_errors=True)
