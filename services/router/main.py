"""Router service: the local Zenoh router every service connects to.

Peers find each other through it (gossip) and then also talk directly, so a restart of the
router does not cut existing links. It listens on ``bus.router_listen`` (default
``tcp/127.0.0.1:7447``). There is no ``zenohd`` on PyPI; a Zenoh session in router mode does
the routing.
"""

from __future__ import annotations

from common.runtime.service import Service, run_service


class RouterService(Service):
    """Zenoh router for the deployment (loopback by default)."""

    name = "router"
    bus_mode = "router"

    def health_detail(self) -> dict[str, str]:
        return {"listen": ", ".join(self.settings.bus.router_listen)}


def main() -> int:
    """``python -m services.router``."""
    return run_service(RouterService)
