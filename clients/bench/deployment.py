"""A private deployment for one benchmark: its own data dir, Zenoh port and key prefix, N
simulated robots and the providers asked for — started and stopped under supervisord."""

from __future__ import annotations

import json
import os
import secrets
import socket
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from clients.cli import supervisor, system
from common.contracts.errors import ConfigError
from common.runtime.bus import Bus
from common.runtime.settings import Settings, load_settings

ROLE_VARIABLES = {
    "task_decomposer": "GTA2_AGENTS__TASK_DECOMPOSER",
    "skill_generator": "GTA2_AGENTS__SKILL_GENERATOR",
    "parameter_setter": "GTA2_AGENTS__PARAMETER_SETTER",
    "pointing": "GTA2_GROUNDING__POINTING",
}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def role_overrides(pairs: list[str], field: str) -> dict[str, str]:
    """``["skill_generator=anthropic"]`` → ``{"GTA2_AGENTS__SKILL_GENERATOR__PROVIDER": …}``."""
    env = {}
    for pair in pairs:
        role, sep, value = pair.partition("=")
        if not sep or role not in ROLE_VARIABLES:
            raise ConfigError(
                f"--{field} {pair!r}: expected ROLE=VALUE with ROLE one of "
                + ", ".join(ROLE_VARIABLES)
            )
        env[f"{ROLE_VARIABLES[role]}__{field.upper()}"] = value
    return env


@contextmanager
def private_deployment(
    data_dir: Path, robots: int, env: dict[str, str], timeout_s: float = 180.0
) -> Iterator[Settings]:
    """Start every service for a benchmark; yields its settings; stops everything after."""
    port = _free_port()
    endpoint = f'["tcp/127.0.0.1:{port}"]'
    overrides = {
        "GTA2_DATA_DIR": str(data_dir),
        "GTA2_BUS__PREFIX": f"bench{secrets.token_hex(3)}",
        "GTA2_BUS__CONNECT": endpoint,
        "GTA2_BUS__ROUTER_LISTEN": endpoint,
        "GTA2_ROBOT__IDS": json.dumps([f"sim{i}" for i in range(robots)]),
        **env,
    }
    saved = {k: os.environ.get(k) for k in overrides}
    os.environ.update(overrides)
    try:
        settings = load_settings()
        supervisor.start(settings)
        try:
            with Bus(settings.bus, name="bench-start") as bus:
                system.wait_all_alive(settings, bus, timeout_s)
            yield settings
        finally:
            supervisor.stop(settings)
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
