"""Router service: the local Zenoh router every service connects to.

Peers find each other through it (gossip) and then also talk directly, so a restart of the
router does not cut existing links. It listens on ``bus.router_listen`` (default
``tcp/127.0.0.1:7447``). There is no ``zenohd`` on PyPI; a Zenoh session in router mode does
the routing.
"""

from __future__ import annotations

import zenoh

from common.runtime.service import Service, run_service
from common.runtime.settings import Settings

ACCESS_LOG = "warn,zenoh::net::routing::interceptor::access_control=trace"
"""Zenoh's log filter with access control on: what each certificate was allowed or denied,
per key, in the router's log."""


class RouterService(Service):
    """Zenoh router for the deployment (loopback by default); with ``bus.security.mode =
    "tls+acl"`` it enforces the access control generated from the manifests and logs what it
    denies."""

    name = "router"
    bus_mode = "router"

    def __init__(self, settings: Settings, instance: str | None = None) -> None:
        super().__init__(settings, instance)
        if settings.bus.security.mode == "tls+acl":
            zenoh.init_log_from_env_or(ACCESS_LOG)

    def health_detail(self) -> dict[str, str]:
        return {
            "listen": ", ".join(self.settings.bus.router_listen),
            "security": self.settings.bus.security.mode,
        }


def main() -> int:
    """``python -m services.router``."""
    return run_service(RouterService)
