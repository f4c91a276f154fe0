"""A private deployment for one benchmark: its own data dir, Zenoh port and key prefix, N
simulated robots and the providers asked for — started and stopped under supervisord.

The benchmark builds the deployment's :class:`~common.runtime.settings.Settings` and hands
them to the supervisor, which passes them on to every service
(:func:`~common.runtime.settings.settings_environment`); this process's environment is never
changed.
"""

from __future__ import annotations

import secrets
import socket
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from clients.cli import supervisor, system
from clients.cli.security import secured
from common.contracts.errors import ConfigError
from common.contracts.stages import PROVIDER_ROLES
from common.runtime.bus import Bus
from common.runtime.settings import Settings, load_settings


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


RoleOverrides = dict[str, dict[str, dict[str, str]]]
"""``{section: {role field: {setting: value}}}``, e.g. ``{"agents": {"skill_generator":
{"provider": "anthropic"}}}``: nested settings overrides for :func:`load_settings`."""


def role_overrides(
    pairs: list[str], field: str, into: RoleOverrides | None = None
) -> RoleOverrides:
    """``["skill_generator=anthropic"]`` with ``field="provider"`` → nested settings overrides."""
    overrides: RoleOverrides = {} if into is None else into
    for pair in pairs:
        role, sep, value = pair.partition("=")
        if not sep or role not in PROVIDER_ROLES:
            raise ConfigError(
                f"--{field} {pair!r}: expected ROLE=VALUE with ROLE one of "
                + ", ".join(PROVIDER_ROLES)
            )
        where = PROVIDER_ROLES[role]
        overrides.setdefault(where.section, {}).setdefault(where.field, {})[field] = value
    return overrides


def deployment_settings(data_dir: Path, robots: int, overrides: dict[str, Any]) -> Settings:
    """The settings of a private deployment: a free loopback port, a fresh key prefix."""
    endpoint = [f"tcp/127.0.0.1:{_free_port()}"]
    bus = {"prefix": f"bench{secrets.token_hex(3)}", "connect": endpoint, "router_listen": endpoint}
    robot = {"ids": [f"sim{i}" for i in range(robots)]}
    return load_settings(data_dir=data_dir, bus=bus, robot=robot, **overrides)


@contextmanager
def private_deployment(
    data_dir: Path,
    robots: int,
    overrides: dict[str, Any],
    timeout_s: float = 180.0,
    *,
    secure: bool = False,
) -> Iterator[Settings]:
    """Start every service for a benchmark; yields its settings; stops everything after.

    ``secure``: on the secured bus (mutual TLS and access control, certificates made in
    ``<data_dir>/certs``); the benchmark is a client of role ``operator``. The deployment is
    tethered to this process: if it dies without cleaning up (SIGKILL), the kernel stops
    supervisord, and supervisord its services."""
    settings = deployment_settings(data_dir, robots, overrides)
    if secure:
        settings = secured(settings)
    try:
        supervisor.start(settings, tethered=True)
        with Bus(settings.bus, name="bench-start") as bus:
            system.wait_all_alive(settings, bus, timeout_s)
        yield settings
    finally:
        supervisor.stop(settings)
