"""Test deployments: real service processes on a private loopback port, prefix and data dir.

Nothing here mocks the bus: a test gets a router process, the services it asks for (each a
separate ``python -m services.<name>`` process), and a bus session of its own.
"""

from __future__ import annotations

import os
import secrets
import signal
import socket
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from common.contracts.messages import Empty, Health
from common.runtime.bus import Bus
from common.runtime.robot_client import RemoteRobot
from common.runtime.settings import REPO_ROOT, Settings, load_settings
from common.runtime.store_client import wait_until


def free_port() -> int:
    """An unused TCP port on 127.0.0.1."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def listening(port: int) -> bool:
    """True when something accepts TCP connections on 127.0.0.1:``port``."""
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=0.5):
            return True
    except OSError:
        return False


def wait_for(condition, timeout_s: float, what: str, interval_s: float = 0.05):
    """Poll ``condition`` until truthy (:func:`common.runtime.store_client.wait_until`); a
    TimeoutError naming ``what`` fails the test after ``timeout_s``."""
    return wait_until(condition, timeout_s, interval_s, what=what)


@dataclass
class ServiceProcess:
    """One service process started by a test."""

    name: str
    popen: subprocess.Popen
    log_path: Path

    def alive(self) -> bool:
        return self.popen.poll() is None

    def kill(self, sig: int = signal.SIGKILL) -> None:
        if self.alive():
            self.popen.send_signal(sig)
            self.popen.wait(timeout=30)

    def stop(self) -> int:
        if self.alive():
            self.popen.terminate()
            try:
                self.popen.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.popen.kill()
                self.popen.wait(timeout=10)
        return self.popen.returncode

    def log(self) -> str:
        return self.log_path.read_text(errors="replace") if self.log_path.exists() else ""


@dataclass
class Deployment:
    """A private gta2 deployment for one test."""

    data_dir: Path
    port: int = field(default_factory=free_port)
    prefix: str = field(default_factory=lambda: f"t{secrets.token_hex(4)}")
    extra_env: dict[str, str] = field(default_factory=dict)
    processes: list[ServiceProcess] = field(default_factory=list)
    launcher: list[str] = field(default_factory=list)
    """Prefix of every command it runs (``ip netns exec HOST``: a host of a test network)."""

    def env(self) -> dict[str, str]:
        """Environment that points a process at this deployment."""
        env = dict(os.environ)
        endpoint = f'["tcp/127.0.0.1:{self.port}"]'
        env.update(
            {
                "GTA2_DATA_DIR": str(self.data_dir),
                "GTA2_BUS__PREFIX": self.prefix,
                "GTA2_BUS__CONNECT": endpoint,
                "GTA2_BUS__ROUTER_LISTEN": endpoint,
                "GTA2_LOG_LEVEL": "INFO",
                "MUJOCO_GL": env.get("MUJOCO_GL", "egl"),
                "PYTHONUNBUFFERED": "1",
            }
        )
        env.update(self.extra_env)
        return env

    def settings(self) -> Settings:
        """Settings as a process of this deployment sees them."""
        saved = dict(os.environ)
        try:
            os.environ.clear()
            os.environ.update(self.env())
            return load_settings()
        finally:
            os.environ.clear()
            os.environ.update(saved)

    def bus(self, name: str = "test") -> Bus:
        """A bus session of the test process (use as a context manager)."""
        return Bus(self.settings().bus, name=name)

    def start(
        self, module: str, *args: str, name: str | None = None, env: dict[str, str] | None = None
    ) -> ServiceProcess:
        """Start ``python -m services.<module> args…``; its output goes to a log file."""
        name = name or module
        logs = self.data_dir / "logs"
        logs.mkdir(parents=True, exist_ok=True)
        log_path = logs / f"{name}-{len(self.processes)}.log"
        process_env = self.env() | (env or {})
        with open(log_path, "wb") as log:
            popen = subprocess.Popen(
                [*self.launcher, sys.executable, "-m", f"services.{module}", *args],
                cwd=REPO_ROOT,
                env=process_env,
                stdout=log,
                stderr=subprocess.STDOUT,
            )
        process = ServiceProcess(name, popen, log_path)
        self.processes.append(process)
        return process

    def start_alive(
        self, module: str, *args: str, env: dict[str, str] | None = None, timeout_s: float = 60.0
    ) -> ServiceProcess:
        """:meth:`start`, then wait until the service holds its liveliness token."""
        process = self.start(module, *args, env=env)
        with self.bus() as bus:
            wait_alive(bus, module, timeout_s=timeout_s)
        return process

    def cli(self, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
        """Run the ``gta2`` command line against this deployment (output captured)."""
        return subprocess.run(
            [*self.launcher, sys.executable, "-m", "clients.cli.main", *args],
            env=self.env(),
            capture_output=True,
            text=True,
            timeout=timeout,
            check=False,
        )

    def stop_all(self) -> None:
        for process in reversed(self.processes):
            process.stop()


def wait_alive(bus: Bus, service: str, timeout_s: float = 30.0, count: int = 1) -> list[str]:
    """Wait until ``count`` instances of ``service`` hold liveliness tokens."""
    selector = bus.keys.alive_instances(service) if service else bus.keys.alive_all()
    return wait_for(
        lambda: (keys := bus.alive(selector)) and len(keys) >= count and keys,
        timeout_s,
        f"{count} live instance(s) of {service}",
    )


def service_pid(bus: Bus, service: str, timeout_s: float = 60.0) -> int:
    """The process id of a live instance of ``service``, as its health reply gives it."""

    def answered() -> int | None:
        for health in bus.request_all(bus.keys.health(service), Empty(), Health, timeout_s=2):
            if isinstance(health, Health):
                return health.pid
        return None

    return wait_for(answered, timeout_s, f"{service} to answer its health")


def play_robot(bus: Bus, robot_id: str = "sim0") -> None:
    """Declare robot ``robot_id``'s liveliness token on ``bus`` (until it closes): the test
    plays that robot's driver, committing its observations itself, so the store admits
    submissions for it. A played robot lists no scene catalogue, so any scene is taken."""
    bus.declare_token(bus.keys.alive("sim_robot", robot_id))


@contextmanager
def remote_robot(robot_id: str = "bench0", timeout_s: float = 10.0) -> Iterator[RemoteRobot]:
    """A router, a store and one sim_robot in a temporary data dir; yields a client of the
    robot (for benchmarks that compare the robot over Zenoh with the robot in process)."""
    with tempfile.TemporaryDirectory() as tmp:
        deployment = Deployment(data_dir=Path(tmp))
        deployment.start("router")
        deployment.start("store")
        deployment.start("sim_robot", "--robot-id", robot_id)
        try:
            with deployment.bus("bench") as bus:
                wait_alive(bus, "sim_robot")
                yield RemoteRobot(bus, robot_id, timeout_s=timeout_s)
        finally:
            deployment.stop_all()
