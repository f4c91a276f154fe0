"""``gta2 certs`` and ``gta2 up --secure``: a deployment's certificates and its secured bus
(:mod:`common.runtime.certs`, :mod:`common.runtime.acl`)."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

from common.runtime.acl import subject_manifests
from common.runtime.certs import CertificateDirectory, make_certificates
from common.runtime.settings import Settings


def holders() -> list[str]:
    """Everyone who gets a certificate: every subject of the access control (each service,
    the router among them, and each client role)."""
    return sorted(m.service for m in subject_manifests())


def ensure_certificates(settings: Settings, hosts: list[str] | None = None) -> Path:
    """The deployment's certificates, made where missing; returns their directory."""
    root = settings.bus.security.certs_dir
    assert root is not None
    directory = CertificateDirectory(root)
    missing = [n for n in holders() if not (root / f"{n}.pem").exists()]
    if missing or not directory.authority.exists():
        make_certificates(root, missing or holders(), hosts)
    return root


def secured(settings: Settings) -> Settings:
    """``settings`` with the bus in ``tls+acl`` mode, certificates made if missing."""
    ensure_certificates(settings)
    security = settings.bus.security.model_copy(update={"mode": "tls+acl"})
    return settings.model_copy(
        update={"bus": settings.bus.model_copy(update={"security": security})}
    )


def cmd_certs(settings: Settings, args: argparse.Namespace, out: Callable[[str], None]) -> int:
    """Make a certificate authority and a certificate for every service and client role."""
    root = Path(args.dir) if args.dir else settings.bus.security.certs_dir
    assert root is not None
    hosts = args.hosts.split(",") if args.hosts else None
    make_certificates(root, holders(), hosts)
    out(f"certificates for {', '.join(holders())} in {root} (authority: {root / 'ca.pem'})")
    out(
        "use them with GTA2_BUS__SECURITY__MODE=tls+acl (or tls) and, where not the default, "
        f"GTA2_BUS__SECURITY__CERTS_DIR={root}"
    )
    return 0
