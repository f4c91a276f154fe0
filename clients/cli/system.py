"""``gta2 up | down | status [--keys]``: the deployment's processes, liveliness and keys."""

from __future__ import annotations

import time
from dataclasses import dataclass

from clients.cli import supervisor
from common.contracts.errors import Gta2Error
from common.contracts.manifest import ServiceManifest
from common.contracts.messages import Empty, Health, RobotQueues
from common.runtime.bus import Bus
from common.runtime.settings import Settings


@dataclass
class ServiceRow:
    """One line of ``gta2 status``."""

    service: str
    instances: list[str]
    supervisor_state: str
    roles: str


def _program_service(program: str) -> str:
    # supervisor names numbered processes "<program>:<program>_<n>"; the service is the program
    return program.split(":", 1)[0]


def alive_services(bus: Bus) -> dict[str, list[str]]:
    """Service → instances with a liveliness token."""
    out: dict[str, list[str]] = {}
    for key in bus.alive(bus.keys.alive_all()):
        parsed = bus.keys.parse_alive(key)
        if parsed:
            out.setdefault(parsed[0], []).append(parsed[1])
    return out


def collect_status(settings: Settings, bus: Bus) -> list[ServiceRow]:
    """Join supervisor state, liveliness and health (roles) per service."""
    states: dict[str, list[str]] = {}
    program_states = supervisor.status(settings)
    for state in program_states:
        states.setdefault(_program_service(state.name), []).append(state.state)
    # Tokens reach a freshly opened session a moment after its first link: give the expected
    # ones a short while to show up before reporting a service as not alive.
    expected = {_program_service(s.name) for s in program_states if s.state == "RUNNING"}
    deadline = time.monotonic() + 2.0
    alive = alive_services(bus)
    while not expected <= set(alive) and time.monotonic() < deadline:
        time.sleep(0.05)
        alive = alive_services(bus)
    roles: dict[str, list[str]] = {}
    for health in bus.request_all(bus.keys.health_all(), Empty(), Health, timeout_s=2.0):
        if isinstance(health, Health):
            for role, info in health.roles.items():
                entry = f"{role}={info.provider}" + (f"/{info.model}" if info.model else "")
                roles.setdefault(health.service, []).append(entry)
    names = list(dict.fromkeys([*supervisor.program_names(), *states, *alive]))
    return [
        ServiceRow(
            service=name,
            instances=sorted(alive.get(name, [])),
            supervisor_state=",".join(states.get(name, [])) or "-",
            roles=", ".join(sorted(set(roles.get(name, [])))),
        )
        for name in names
    ]


def format_status(rows: list[ServiceRow]) -> str:
    """A fixed-width table."""
    lines = [f"{'SERVICE':<12} {'ALIVE':<6} {'SUPERVISOR':<18} {'INSTANCES':<28} ROLES"]
    for row in rows:
        lines.append(
            f"{row.service:<12} {'yes' if row.instances else 'no':<6} "
            f"{row.supervisor_state:<18} {','.join(row.instances) or '-':<28} "
            f"{row.roles}"
        )
    return "\n".join(lines)


def format_queues(queues: RobotQueues) -> str:
    """Each robot's queue: open runs, how long the oldest has waited, the robot's pace."""
    lines = [f"{'ROBOT':<12} {'QUEUED':<7} {'OLDEST WAIT':<12} PACE"]
    for queue in queues.robots:
        wait = f"{queue.oldest_wait_s:.0f} s" if queue.oldest_wait_s is not None else "-"
        pace = f"{queue.pace_s:.1f} s/run" if queue.pace_s is not None else "-"
        lines.append(f"{queue.robot_id:<12} {queue.open_runs:<7} {wait:<12} {pace}")
    return "\n".join(lines)


def collect_manifests(bus: Bus) -> dict[str, ServiceManifest]:
    """Service → its manifest, as the live instances report it in their health replies."""
    manifests: dict[str, ServiceManifest] = {}
    for health in bus.request_all(bus.keys.health_all(), Empty(), Health, timeout_s=2.0):
        if isinstance(health, Health) and health.manifest is not None:
            manifests.setdefault(health.service, health.manifest)
    return dict(sorted(manifests.items()))


def format_manifests(manifests: dict[str, ServiceManifest], prefix: str) -> str:
    """``gta2 status --keys``: every key each live service uses, under the prefix."""
    lines = [f"keys under {prefix}/ (placeholders in braces, Zenoh wildcards * and **)"]
    for service, manifest in manifests.items():
        lines.append(f"\n{service}: {manifest.description}".rstrip(": "))
        lines.extend(f"  {line}" for line in manifest.lines())
    return "\n".join(lines)


def wait_all_alive(settings: Settings, bus: Bus, timeout_s: float) -> list[ServiceRow]:
    """Wait until every program this host runs has a liveliness token."""
    expected = set(supervisor.started_programs(settings))
    deadline = time.monotonic() + timeout_s
    while True:
        alive = alive_services(bus)
        missing = sorted(expected - set(alive))
        if not missing:
            return collect_status(settings, bus)
        if time.monotonic() > deadline:
            raise Gta2Error(
                f"services not alive after {timeout_s:.0f} s: {', '.join(missing)}",
                hint=f"see the logs in {settings.logs_dir}",
            )
        time.sleep(0.2)
