"""Test hosts in Linux network namespaces: each host a namespace with loopback and one
address on a shared LAN (a bridge in a namespace of its own, joined by a veth pair per
host). Nothing is touched outside the namespaces this makes, and all of them go at the end.
Needs root (``ip netns``, from Debian's iproute2)."""

from __future__ import annotations

import secrets
import subprocess
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, timeout=30)


@dataclass(frozen=True)
class Host:
    """One test host: its namespace, its LAN address and the LAN end of its link."""

    name: str
    namespace: str
    address: str
    lan_end: str

    @property
    def launcher(self) -> list[str]:
        """Command prefix that runs a program on this host."""
        return ["ip", "netns", "exec", self.namespace]


@dataclass
class Lan:
    """Hosts on one LAN; :meth:`cut` and :meth:`restore` take a host's link down and up."""

    namespace: str
    hosts: dict[str, Host]

    def cut(self, host: str) -> None:
        _ip("-n", self.namespace, "link", "set", self.hosts[host].lan_end, "down")

    def restore(self, host: str) -> None:
        _ip("-n", self.namespace, "link", "set", self.hosts[host].lan_end, "up")


@contextmanager
def lan(names: list[str]) -> Iterator[Lan]:
    """Hosts ``names`` on a fresh LAN (10.<random>.<random>.0/24); removed afterwards."""
    tag = secrets.token_hex(3)
    subnet = f"10.{secrets.randbelow(200) + 20}.{secrets.randbelow(250)}"
    switch = f"g2{tag}lan"
    made = [switch]
    try:
        _ip("netns", "add", switch)
        _ip("-n", switch, "link", "add", "br0", "type", "bridge")
        _ip("-n", switch, "link", "set", "br0", "up")
        hosts = {}
        for index, name in enumerate(names, start=1):
            namespace = f"g2{tag}{name}"
            host_end, lan_end = f"g2{tag}h{index}", f"g2{tag}l{index}"
            _ip("netns", "add", namespace)
            made.append(namespace)
            _ip("link", "add", host_end, "type", "veth", "peer", "name", lan_end)
            _ip("link", "set", host_end, "netns", namespace)
            _ip("link", "set", lan_end, "netns", switch)
            address = f"{subnet}.{index}"
            _ip("-n", namespace, "addr", "add", f"{address}/24", "dev", host_end)
            _ip("-n", namespace, "link", "set", host_end, "up")
            _ip("-n", namespace, "link", "set", "lo", "up")
            _ip("-n", switch, "link", "set", lan_end, "master", "br0")
            _ip("-n", switch, "link", "set", lan_end, "up")
            hosts[name] = Host(name, namespace, address, lan_end)
        yield Lan(switch, hosts)
    finally:
        for namespace in reversed(made):
            subprocess.run(
                ["ip", "netns", "del", namespace], check=False, capture_output=True, timeout=30
            )
