"""One supervised deployment (every service a separate process) shared by the e2e tests."""

from __future__ import annotations

import subprocess
from collections.abc import Iterator
from contextlib import contextmanager

import pytest

from tests.support.deployment import Deployment


def gta2(
    deployment: Deployment, *args: str, timeout: float = 900, check: bool = True
) -> subprocess.CompletedProcess:
    """Run the ``gta2`` command line against ``deployment``; a crash fails the test."""
    result = deployment.cli(*args, timeout=timeout)
    if check and result.returncode not in (0, 1):
        raise AssertionError(
            f"gta2 {' '.join(args)} failed ({result.returncode}):\n{result.stdout}\n{result.stderr}"
        )
    return result


@contextmanager
def supervised(deployment: Deployment, *up_options: str) -> Iterator[str]:
    """``gta2 up [up_options]`` for ``deployment``; yields what it printed; ``gta2 down``
    afterwards (also when ``up`` fails, which fails the caller)."""
    up = gta2(deployment, "up", *up_options, "--timeout", "240", check=False)
    try:
        if up.returncode != 0:
            raise AssertionError(f"gta2 up failed:\n{up.stdout}\n{up.stderr}")
        yield up.stdout
    finally:
        gta2(deployment, "down", check=False)


@pytest.fixture(scope="module")
def system(tmp_path_factory):
    """``gta2 up`` on a private port, prefix and data dir; ``gta2 down`` afterwards."""
    deployment = Deployment(data_dir=tmp_path_factory.mktemp("e2e") / "data")
    with supervised(deployment):
        yield deployment
