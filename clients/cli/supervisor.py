"""``gta2 up`` / ``gta2 down`` / supervisor state: the process supervisor of a deployment.

The configuration is the static file ``deploy/supervisord.conf``; this module supplies the
environment it expands (data dir, interpreter, repository root, robot count) and talks to the
running supervisord through ``supervisorctl``.
"""

from __future__ import annotations

import configparser
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from common.contracts.errors import ConfigError, Gta2Error
from common.runtime.lifetime import tethered_command
from common.runtime.settings import REPO_ROOT, Settings, settings_environment

CONF = REPO_ROOT / "deploy" / "supervisord.conf"


@dataclass(frozen=True)
class ProgramState:
    """One line of ``supervisorctl status``."""

    name: str
    state: str
    detail: str


def _bin(name: str) -> str:
    candidate = Path(sys.executable).with_name(name)
    return str(candidate) if candidate.exists() else name


def started_programs(settings: Settings) -> list[str]:
    """The programs this host runs (``host.services``; all when empty)."""
    programs = program_names()
    chosen = settings.host.services or programs
    unknown = sorted(set(chosen) - set(programs))
    if unknown:
        raise ConfigError(
            f"host.services names {', '.join(unknown)}; programs: {', '.join(programs)}"
        )
    return [p for p in programs if p in chosen]


def supervisor_environment(settings: Settings) -> dict[str, str]:
    """Environment for supervisord and, through it, every service process."""
    env = settings_environment(settings)
    started = started_programs(settings)
    env.update({f"GTA2_START_{p.upper()}": str(p in started).lower() for p in program_names()})
    env.update(
        {
            "GTA2_DATA_DIR": str(settings.data_dir.resolve()),
            "GTA2_PYTHON": sys.executable,
            "GTA2_REPO": str(REPO_ROOT),
            "GTA2_ROBOTS": str(len(settings.robot.ids)),
            "MUJOCO_GL": env.get("MUJOCO_GL", "egl"),
            "PYTHONUNBUFFERED": "1",
        }
    )
    return env


def program_names(conf: Path = CONF) -> list[str]:
    """Program names declared in the supervisor config."""
    parser = configparser.RawConfigParser()
    parser.read(conf)
    return [s.split(":", 1)[1] for s in parser.sections() if s.startswith("program:")]


def _ctl(settings: Settings, *args: str, check: bool = False) -> subprocess.CompletedProcess:
    return subprocess.run(
        [_bin("supervisorctl"), "-c", str(CONF), *args],
        env=supervisor_environment(settings),
        capture_output=True,
        text=True,
        check=check,
        timeout=60,
    )


def _pid(settings: Settings) -> int | None:
    pidfile = settings.data_dir / "supervisord.pid"
    try:
        pid = int(pidfile.read_text().strip())
        os.kill(pid, 0)
    except (OSError, ValueError):
        return None
    return pid


def is_running(settings: Settings) -> bool:
    """True if this deployment's supervisord is running."""
    return _pid(settings) is not None


def start(settings: Settings, *, tethered: bool = False, timeout_s: float = 60.0) -> None:
    """Start supervisord with every program; no-op if already running.

    By default supervisord daemonises and outlives the caller (``gta2 up``). ``tethered``
    keeps it a child that gets SIGTERM when this process exits, however it exits (a
    benchmark's private deployment ends with its client, even one killed with SIGKILL).
    """
    if is_running(settings):
        return
    (settings.data_dir / "logs").mkdir(parents=True, exist_ok=True)
    if tethered:
        _start_tethered(settings, timeout_s)
        return
    result = subprocess.run(
        [_bin("supervisord"), "-c", str(CONF)],
        check=False,
        env=supervisor_environment(settings),
        capture_output=True,
        text=True,
        timeout=60,
    )
    if result.returncode != 0:
        raise Gta2Error(
            f"supervisord did not start: {result.stderr.strip() or result.stdout}",
            hint=f"see {settings.data_dir / 'logs' / 'supervisord.log'}",
        )


def _start_tethered(settings: Settings, timeout_s: float) -> None:
    log_path = settings.data_dir / "logs" / "supervisord.log"
    process = subprocess.Popen(
        tethered_command([_bin("supervisord"), "--nodaemon", "-c", str(CONF)]),
        env=supervisor_environment(settings),
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + timeout_s
    while _pid(settings) != process.pid:
        if process.poll() is not None or time.monotonic() > deadline:
            process.kill()
            raise Gta2Error(
                f"supervisord did not start (exit status {process.poll()})",
                hint=f"see {log_path}",
            )
        time.sleep(0.05)  # supervisord writes its pid file once it serves


def status(settings: Settings) -> list[ProgramState]:
    """Supervisor's view of every program (empty when supervisord is not running)."""
    if not is_running(settings):
        return []
    out = _ctl(settings, "status").stdout
    states = []
    for line in out.splitlines():
        parts = line.split(None, 2)
        if len(parts) >= 2:
            states.append(ProgramState(parts[0], parts[1], parts[2] if len(parts) > 2 else ""))
    return states


def stop(settings: Settings, timeout_s: float = 60.0) -> bool:
    """Shut supervisord and every program down; True if it was running."""
    pid = _pid(settings)
    if pid is None:
        return False
    _ctl(settings, "shutdown")
    deadline = time.monotonic() + timeout_s
    while _pid(settings) is not None:
        if time.monotonic() > deadline:
            os.kill(pid, signal.SIGKILL)
            raise ConfigError(f"supervisord {pid} did not stop in {timeout_s:.0f} s; killed it")
        time.sleep(0.1)
    return True
