"""A real PostgreSQL server for tests: the Debian package's ``initdb`` and ``pg_ctl`` run on a
cluster in a temporary directory, listening on a free loopback port (trust authentication,
nothing else can reach it). As root, the server runs as the ``postgres`` user, since
PostgreSQL refuses to run as root."""

from __future__ import annotations

import os
import pwd
import secrets
import shutil
import subprocess
from pathlib import Path

import psycopg

from tests.support.deployment import free_port

SUPERUSER = "gta2"
"""The cluster's superuser (``initdb -U``)."""


def _binaries() -> Path:
    """The directory of ``pg_ctl`` and ``initdb`` (PATH first, then Debian's versioned dirs)."""
    found = shutil.which("pg_ctl")
    if found:
        return Path(found).resolve().parent
    versions = sorted(Path("/usr/lib/postgresql").glob("*/bin/pg_ctl"))
    if not versions:
        raise RuntimeError(
            "PostgreSQL is not installed: the store tests on PostgreSQL need its server "
            "(Debian package postgresql; 'make setup' installs it)"
        )
    return versions[-1].parent


class PostgresServer:
    """One PostgreSQL cluster in ``root``; :meth:`database` makes an empty database."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.data = root / "cluster"
        self.port = free_port()
        self.bin = _binaries()
        self._as_user = os.geteuid() == 0

    def _run(self, *args: str) -> None:
        command = [str(self.bin / args[0]), *args[1:]]
        if self._as_user:
            command = ["runuser", "-u", "postgres", "--", *command]
        subprocess.run(command, check=True, capture_output=True, timeout=120)

    def start(self) -> PostgresServer:
        self.root.mkdir(parents=True, exist_ok=True)
        if self._as_user:
            user = pwd.getpwnam("postgres")
            os.chown(self.root, user.pw_uid, user.pw_gid)
        self._run("initdb", "-D", str(self.data), "-U", SUPERUSER, "--auth=trust", "-E", "UTF8")
        options = f"-c listen_addresses=127.0.0.1 -p {self.port} -k {self.root}"
        log = self.root / "server.log"
        self._run("pg_ctl", "-D", str(self.data), "-l", str(log), "-o", options, "-w", "start")
        return self

    def stop(self) -> None:
        self._run("pg_ctl", "-D", str(self.data), "-m", "immediate", "-w", "stop")

    def dsn(self, dbname: str = "postgres") -> str:
        return f"postgresql://{SUPERUSER}@127.0.0.1:{self.port}/{dbname}"

    def database(self) -> str:
        """A new empty database; returns its DSN."""
        name = f"store_{secrets.token_hex(4)}"
        with psycopg.connect(self.dsn(), autocommit=True) as admin:
            admin.execute(f"CREATE DATABASE {name}")
        return self.dsn(name)
