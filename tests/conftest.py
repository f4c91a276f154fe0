"""Shared fixtures: private deployments with real processes on loopback."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from tests.support.deployment import Deployment, wait_alive


@pytest.fixture
def deployment(tmp_path):
    """A router process on a private port; start more services with ``deployment.start``."""
    dep = Deployment(data_dir=tmp_path / "data")
    router = dep.start("router")
    try:
        with dep.bus("fixture") as bus:
            wait_alive(bus, "router", timeout_s=30)
        yield dep
    finally:
        dep.stop_all()
        if router.alive():
            router.kill()
