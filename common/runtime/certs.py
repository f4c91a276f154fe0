"""Certificates for the bus: a deployment's own certificate authority, and one certificate per
service and per person (``gta2 certs``), made with the ``cryptography`` package.

A certificate's common name is who holds it: a service name (``store``, ``executor``…), or a
client role (``operator`` may submit, give feedback and read; ``viewer`` may only read). The
Zenoh routers check every link's certificate against the authority (mutual TLS) and match the
common name against the access-control rules (:mod:`common.runtime.acl`). Keys are EC P-256 in
PKCS #8 PEM; certificates are valid for ``days`` and name the hosts a router listens on.
"""

from __future__ import annotations

import datetime
import ipaddress
from dataclasses import dataclass
from pathlib import Path

from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

from common.contracts.errors import ConfigError

CLIENT_ROLES = ("operator", "viewer")
"""Certificates for people and their tools, beside the services' own."""

CA_NAME = "gta2 deployment CA"


@dataclass(frozen=True)
class Identity:
    """One holder's certificate and key files (PEM)."""

    name: str
    certificate: Path
    private_key: Path


@dataclass(frozen=True)
class CertificateDirectory:
    """Where a deployment's certificates live: ``ca.pem``, ``<name>.pem``, ``<name>.key``."""

    root: Path

    @property
    def authority(self) -> Path:
        """The certificate authority every link is checked against."""
        return self.root / "ca.pem"

    def identity(self, name: str) -> Identity:
        """The certificate of ``name``; a clear error if it was never made."""
        found = Identity(name, self.root / f"{name}.pem", self.root / f"{name}.key")
        if not found.certificate.exists() or not self.authority.exists():
            made = sorted(p.stem for p in self.root.glob("*.pem") if p.stem != "ca")
            raise ConfigError(
                f"no certificate for {name!r} in {self.root}"
                + (f"; made: {', '.join(made)}" if made else ""),
                hint="make them with 'gta2 certs' (or 'gta2 up --secure')",
            )
        return found


def _name(common_name: str) -> x509.Name:
    return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, common_name)])


def _write_key(path: Path, key: ec.EllipticCurvePrivateKey) -> None:
    path.write_bytes(
        key.private_bytes(
            serialization.Encoding.PEM,
            serialization.PrivateFormat.PKCS8,
            serialization.NoEncryption(),
        )
    )
    path.chmod(0o600)


def _alt_names(hosts: list[str]) -> x509.SubjectAlternativeName:
    names: list[x509.GeneralName] = []
    for host in hosts:
        try:
            names.append(x509.IPAddress(ipaddress.ip_address(host)))
        except ValueError:
            names.append(x509.DNSName(host))
    return x509.SubjectAlternativeName(names)


def make_certificates(
    root: Path, names: list[str], hosts: list[str] | None = None, days: int = 365
) -> CertificateDirectory:
    """A new authority in ``root`` (kept if one is there) and a certificate for each name.

    ``hosts`` are the names and addresses the routers are reached at (default: localhost
    and 127.0.0.1); every certificate carries them, since any holder may run a router.
    """
    root.mkdir(parents=True, exist_ok=True)
    directory = CertificateDirectory(root)
    now = datetime.datetime.now(datetime.UTC)
    ca_key_path = root / "ca.key"
    if directory.authority.exists() and ca_key_path.exists():
        ca_key = serialization.load_pem_private_key(ca_key_path.read_bytes(), password=None)
        ca = x509.load_pem_x509_certificate(directory.authority.read_bytes())
    else:
        ca_key = ec.generate_private_key(ec.SECP256R1())
        ca = (
            x509.CertificateBuilder()
            .subject_name(_name(CA_NAME))
            .issuer_name(_name(CA_NAME))
            .public_key(ca_key.public_key())
            .serial_number(x509.random_serial_number())
            .not_valid_before(now - datetime.timedelta(minutes=5))
            .not_valid_after(now + datetime.timedelta(days=days))
            .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
            .add_extension(
                x509.KeyUsage(
                    digital_signature=True,
                    key_cert_sign=True,
                    crl_sign=True,
                    content_commitment=False,
                    key_encipherment=False,
                    data_encipherment=False,
                    key_agreement=False,
                    encipher_only=False,
                    decipher_only=False,
                ),
                critical=True,
            )
            .sign(ca_key, hashes.SHA256())
        )
        _write_key(ca_key_path, ca_key)  # type: ignore[arg-type]
        directory.authority.write_bytes(ca.public_bytes(serialization.Encoding.PEM))
    alt_names = _alt_names(hosts or ["localhost", "127.0.0.1"])
    for name in names:
        key = ec.generate_private_key(ec.SECP256R1())
        certificate = (
            x509.CertificateBuilder()
            .subject_name(_name(name))
            .issuer_name(ca.subject)
            .public_key(key.public_key())
            .serial_number(x509.random_serial_number())
            .not_valid_before(now - datetime.timedelta(minutes=5))
            .not_valid_after(now + datetime.timedelta(days=days))
            .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
            .add_extension(alt_names, critical=False)
            .add_extension(
                x509.ExtendedKeyUsage(
                    [ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]
                ),
                critical=False,
            )
            .sign(ca_key, hashes.SHA256())  # type: ignore[arg-type]
        )
        _write_key(root / f"{name}.key", key)
        (root / f"{name}.pem").write_bytes(certificate.public_bytes(serialization.Encoding.PEM))
    return directory
