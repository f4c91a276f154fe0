"""A local PostgreSQL server for the store: the Debian package's ``initdb`` and ``pg_ctl`` run a
cluster in a directory of the deployment (``gta2 up --store postgres``) or of a test, on a
loopback port with trust authentication (nothing else can reach it). As root, the server runs
as the ``postgres`` user, since PostgreSQL refuses to run as root."""

from __future__ import annotations

import os
import pwd
import secrets
import shutil
import subprocess
from pathlib import Path

import psycopg

from common.contracts.errors import ConfigError
from common.runtime.settings import Settings

SUPERUSER = "gta2"
"""The cluster's superuser (``initdb -U``)."""


def _binaries() -> Path:
    """The directory of ``pg_ctl`` and ``initdb`` (PATH first, then Debian's versioned dirs)."""
    found = shutil.which("pg_ctl")
    if found:
        return Path(found).resolve().parent
    versions = sorted(Path("/usr/lib/postgresql").glob("*/bin/pg_ctl"))
    if not versions:
        raise ConfigError(
            "PostgreSQL is not installed: a local PostgreSQL store needs its server",
            hint="install the Debian package postgresql ('make setup' does)",
        )
    return versions[-1].parent


class PostgresServer:
    """One PostgreSQL cluster in ``root`` on ``port``; :meth:`database` makes an empty one."""

    def __init__(self, root: Path, port: int) -> None:
        self.root = root
        self.data = root / "cluster"
        self.port = port
        self.bin = _binaries()
        self._as_user = os.geteuid() == 0

    def _run(self, *args: str) -> None:
        command = [str(self.bin / args[0]), *args[1:]]
        if self._as_user:
            command = ["runuser", "-u", "postgres", "--", *command]
        result = subprocess.run(command, check=False, capture_output=True, text=True, timeout=120)
        if result.returncode != 0:
            raise ConfigError(
                f"PostgreSQL's {args[0]} failed: {(result.stderr or result.stdout).strip()}",
                hint=f"see {self.root / 'server.log'}"
                + (
                    "; as root, the server runs as the postgres user, which must be able to "
                    "reach that directory"
                    if self._as_user
                    else ""
                ),
            )

    def running(self) -> bool:
        """Whether the cluster's server is up."""
        return (self.data / "postmaster.pid").exists()

    def start(self) -> PostgresServer:
        """Make the cluster if there is none, and start its server (no-op if running)."""
        self.root.mkdir(parents=True, exist_ok=True)
        if self._as_user:
            user = pwd.getpwnam("postgres")
            os.chown(self.root, user.pw_uid, user.pw_gid)
        if not (self.data / "PG_VERSION").exists():
            self._run("initdb", "-D", str(self.data), "-U", SUPERUSER, "--auth=trust", "-E", "UTF8")
        if not self.running():
            options = f"-c listen_addresses=127.0.0.1 -p {self.port} -k {self.root}"
            log = self.root / "server.log"
            self._run("pg_ctl", "-D", str(self.data), "-l", str(log), "-o", options, "-w", "start")
        return self

    def stop(self, mode: str = "fast") -> None:
        """Stop the server (``fast``: clean; ``immediate``: as after a crash)."""
        if self.running():
            self._run("pg_ctl", "-D", str(self.data), "-m", mode, "-w", "stop")

    def dsn(self, dbname: str = "postgres") -> str:
        return f"postgresql://{SUPERUSER}@127.0.0.1:{self.port}/{dbname}"

    def database(self, name: str | None = None) -> str:
        """Database ``name`` (a new one if None), made if missing; returns its DSN."""
        name = name or f"store_{secrets.token_hex(4)}"
        with psycopg.connect(self.dsn(), autocommit=True) as admin:
            exists = admin.execute("SELECT 1 FROM pg_database WHERE datname=%s", (name,))
            if exists.fetchone() is None:
                admin.execute(f'CREATE DATABASE "{name}"')
        return self.dsn(name)


def for_deployment(settings: Settings) -> PostgresServer:
    """The local server of ``gta2 up --store postgres``: ``<data_dir>/postgres``."""
    return PostgresServer(settings.data_dir / "postgres", settings.store.local_postgres_port)
