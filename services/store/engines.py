"""The databases the store runs on: one SQLite file, or a PostgreSQL server that several store
instances share (``store.backend``).

An engine owns one connection and what differs between the two SQL dialects: the schema's
column types, how the schema version is kept, how a write transaction excludes other writers
of the same run, and the placeholder style. :class:`~services.store.db.StoreDB` writes its
statements once, with ``?`` placeholders, against :class:`Connection`.
"""

from __future__ import annotations

import logging
import sqlite3
import threading
from abc import ABC, abstractmethod
from collections.abc import Iterator, Sequence
from contextlib import AbstractContextManager, contextmanager
from pathlib import Path
from typing import Any, ClassVar, Protocol

import psycopg
from psycopg.conninfo import conninfo_to_dict

from common.contracts.errors import ConfigError, PeerUnavailableError

log = logging.getLogger(__name__)

SCHEMA: tuple[str, ...] = (
    # version 1
    """
    CREATE TABLE runs (
        run_id TEXT PRIMARY KEY,
        created_at TEXT NOT NULL,
        robot_id TEXT NOT NULL,
        request {blob} NOT NULL,
        tags TEXT NOT NULL DEFAULT '{{}}'
    );
    CREATE TABLE artifacts (
        run_id TEXT NOT NULL REFERENCES runs(run_id),
        stage TEXT NOT NULL,
        version INTEGER NOT NULL,
        inputs TEXT NOT NULL,
        feedback_id TEXT,
        dedupe_key TEXT NOT NULL,
        provenance {blob} NOT NULL,
        content {blob} NOT NULL,
        created_at TEXT NOT NULL,
        PRIMARY KEY (run_id, stage, version),
        UNIQUE (run_id, stage, dedupe_key)
    );
    CREATE TABLE errors (
        id {serial},
        run_id TEXT NOT NULL REFERENCES runs(run_id),
        stage TEXT NOT NULL,
        inputs TEXT NOT NULL,
        feedback_id TEXT,
        body {blob} NOT NULL,
        created_at TEXT NOT NULL
    );
    CREATE INDEX errors_by_run ON errors (run_id, stage);
    CREATE TABLE feedback (
        seq {serial},
        id TEXT NOT NULL UNIQUE,
        run_id TEXT NOT NULL REFERENCES runs(run_id),
        stage TEXT NOT NULL,
        body {blob} NOT NULL,
        created_at TEXT NOT NULL
    );
    CREATE INDEX feedback_by_run ON feedback (run_id, stage);
    CREATE TABLE skills (
        name TEXT PRIMARY KEY,
        body {blob} NOT NULL,
        created_at TEXT NOT NULL,
        source_run TEXT
    );
    """,
    # version 2: artifacts made while a program ran (RegroundMark as JSON; NULL otherwise)
    """
    ALTER TABLE artifacts ADD COLUMN reground TEXT;
    """,
    # version 3: large contents (observations) kept once by the SHA-256 of their encoding;
    # such an artifact's own content is empty and content_digest names its blob
    """
    CREATE TABLE blobs (
        digest TEXT PRIMARY KEY,
        body {blob} NOT NULL,
        created_at TEXT NOT NULL
    );
    ALTER TABLE artifacts ADD COLUMN content_digest TEXT REFERENCES blobs(digest);
    """,
)
"""The schema's migrations, one per version, with the dialect's types as ``{blob}`` (binary
payloads) and ``{serial}`` (an auto-numbered integer key)."""


class Cursor(Protocol):
    """What a statement returns: rows, one or all."""

    def fetchone(self) -> Sequence[Any] | None: ...

    def fetchall(self) -> list[Sequence[Any]]: ...

    def __iter__(self) -> Iterator[Sequence[Any]]: ...


class Connection(Protocol):
    """A connection inside a transaction (or outside one, for reads)."""

    def execute(self, sql: str, parameters: Sequence[Any] = ...) -> Cursor: ...


class Engine(ABC):
    """One connection to the store's database, thread-safe (one statement at a time)."""

    backend: ClassVar[str]
    types: ClassVar[dict[str, str]]
    """The dialect's column types for :data:`SCHEMA`'s placeholders."""

    def __init__(self) -> None:
        self._lock = threading.RLock()

    @property
    def migrations(self) -> tuple[str, ...]:
        """:data:`SCHEMA` in this dialect."""
        return tuple(m.format(**self.types) for m in SCHEMA)

    @abstractmethod
    def describe(self) -> str:
        """Where the data lives, for health replies and logs (no secrets)."""

    @abstractmethod
    def _connection(self) -> Connection: ...

    @abstractmethod
    def transaction(self, lock: str | None = None) -> AbstractContextManager[Connection]:
        """A write transaction, committed when the block ends without error; with ``lock``,
        no other transaction (of any store instance) holding the same name runs meanwhile."""

    @abstractmethod
    def migration_lock(self) -> AbstractContextManager[None]:
        """Held around the migration's transaction: one instance migrates, the others wait
        and then find the schema migrated."""

    @abstractmethod
    def schema_version(self, db: Connection) -> int:
        """The schema version the database is at (0: empty)."""

    @abstractmethod
    def set_schema_version(self, db: Connection, version: int) -> None:
        """Inside the migration's transaction: record ``version``."""

    @abstractmethod
    def close(self) -> None:
        """Close the connection (and stop any helper thread)."""

    @contextmanager
    def reading(self) -> Iterator[Connection]:
        """The connection for reads, held for the block."""
        with self._lock:
            yield self._connection()


WAL_BACKSTOP_PAGES = 16384
"""Pages (4 KiB) the write-ahead log may grow to before a commit checkpoints it itself."""


class SqliteEngine(Engine):
    """One SQLite file in WAL mode.

    The write-ahead log is copied into the database file by a thread of its own every
    ``checkpoint_every_s`` (a passive checkpoint: it waits for no reader or writer), so a
    commit only appends to the log; SQLite's own checkpoint, run inside the commit that
    crosses :data:`WAL_BACKSTOP_PAGES`, stays as a backstop. A 3.4 MB observation commits in
    ~15 ms instead of 28–55 ms (``/tmp`` on this machine, synchronous FULL). None: SQLite
    checkpoints in commits as it does by default.
    """

    backend = "sqlite"
    types: ClassVar[dict[str, str]] = {
        "blob": "BLOB",
        "serial": "INTEGER PRIMARY KEY AUTOINCREMENT",
    }

    def __init__(
        self, path: Path, *, synchronous: str = "FULL", checkpoint_every_s: float | None = None
    ) -> None:
        super().__init__()
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self._db = sqlite3.connect(path, check_same_thread=False, isolation_level=None)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute(f"PRAGMA synchronous={synchronous}")
        self._db.execute("PRAGMA foreign_keys=ON")
        self._db.execute("PRAGMA busy_timeout=5000")
        self._closed = threading.Event()
        self._checkpointer: threading.Thread | None = None
        if checkpoint_every_s is not None:
            self._db.execute(f"PRAGMA wal_autocheckpoint={WAL_BACKSTOP_PAGES}")
            self._checkpointer = threading.Thread(
                target=self._checkpoint_loop,
                args=(checkpoint_every_s, synchronous),
                name="store:checkpoint",
                daemon=True,
            )
            self._checkpointer.start()

    def describe(self) -> str:
        return str(self.path)

    def _connection(self) -> Connection:
        return self._db

    def _checkpoint_loop(self, every_s: float, synchronous: str) -> None:
        connection = sqlite3.connect(self.path, isolation_level=None)
        connection.execute(f"PRAGMA synchronous={synchronous}")
        connection.execute("PRAGMA busy_timeout=5000")
        try:
            while not self._closed.wait(every_s):
                try:
                    connection.execute("PRAGMA wal_checkpoint(PASSIVE)")
                except sqlite3.Error as exc:  # busy or full disk: the next round tries again
                    log.warning("store checkpoint of %s failed: %s", self.path, exc)
        finally:
            connection.close()

    @contextmanager
    def transaction(self, lock: str | None = None) -> Iterator[Connection]:
        """One IMMEDIATE transaction: it holds SQLite's write lock (the whole file) from its
        start, so ``lock`` needs nothing more."""
        del lock
        with self._lock:
            self._db.execute("BEGIN IMMEDIATE")
            try:
                yield self._db
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            self._db.execute("COMMIT")

    @contextmanager
    def migration_lock(self) -> Iterator[None]:
        yield  # the IMMEDIATE transaction holds the whole file's write lock already

    def schema_version(self, db: Connection) -> int:
        return db.execute("PRAGMA user_version").fetchone()[0]

    def set_schema_version(self, db: Connection, version: int) -> None:
        db.execute(f"PRAGMA user_version={int(version)}")

    def integrity_check(self) -> str:
        """``PRAGMA integrity_check`` ("ok" when healthy)."""
        with self._lock:
            return self._db.execute("PRAGMA integrity_check").fetchone()[0]

    def close(self) -> None:
        self._closed.set()
        if self._checkpointer is not None:
            self._checkpointer.join(timeout=10.0)
        with self._lock:
            self._db.close()


class _PostgresConnection:
    """A psycopg connection that takes the store's ``?`` placeholders."""

    def __init__(self, connection: Any) -> None:
        self._connection = connection
        self._translated: dict[str, str] = {}

    def execute(self, sql: str, parameters: Sequence[Any] = ()) -> Cursor:
        text = self._translated.get(sql)
        if text is None:
            text = self._translated[sql] = sql.replace("?", "%s")
        return self._connection.execute(text, tuple(parameters))


class PostgresEngine(Engine):
    """A PostgreSQL database, which several store instances may share.

    Each write transaction first takes a transaction-scoped advisory lock on the run it
    writes (:meth:`transaction`), so that two instances never number the same version twice;
    a commit is durable when PostgreSQL acknowledges it (``synchronous_commit`` on).
    ``dsn`` is a libpq connection string; a password is best left to ``PGPASSWORD`` or
    ``~/.pgpass``.
    """

    backend = "postgres"
    types: ClassVar[dict[str, str]] = {"blob": "BYTEA", "serial": "BIGSERIAL PRIMARY KEY"}

    def __init__(self, dsn: str, connect_timeout_s: float = 10.0) -> None:
        super().__init__()
        if not dsn:
            raise ConfigError(
                "store.backend is postgres but store.postgres_dsn is empty",
                hint="set GTA2_STORE__POSTGRES_DSN, e.g. postgresql://gta2@db-host:5432/gta2",
            )
        self._dsn = dsn
        self._connect_timeout_s = connect_timeout_s
        self._raw: psycopg.Connection | None = None
        self._db = self._connect()

    def _connect(self) -> _PostgresConnection:
        try:
            self._raw = psycopg.connect(
                self._dsn, autocommit=True, connect_timeout=max(1, int(self._connect_timeout_s))
            )
        except psycopg.OperationalError as exc:
            raise self._unreachable(exc) from exc
        return _PostgresConnection(self._raw)

    def _unreachable(self, exc: Exception) -> PeerUnavailableError:
        return PeerUnavailableError(
            f"the PostgreSQL store at {self.describe()} is unreachable: {exc}".strip(),
            hint="is the server running, and does store.postgres_dsn name it?",
        )

    def describe(self) -> str:
        info = conninfo_to_dict(self._dsn)
        host = info.get("host", "localhost")
        return f"postgresql://{info.get('user', '')}@{host}:{info.get('port', 5432)}/" + str(
            info.get("dbname", "")
        )

    def _connection(self) -> Connection:
        if self._raw is None or self._raw.closed:
            self._db = self._connect()  # the server restarted, or the link was cut
        return self._db

    @contextmanager
    def reading(self) -> Iterator[Connection]:
        with self._lock:
            try:
                yield self._connection()
            except psycopg.OperationalError as exc:
                raise self._unreachable(exc) from exc

    @contextmanager
    def transaction(self, lock: str | None = None) -> Iterator[Connection]:
        """A transaction; ``lock`` is taken as a transaction-scoped advisory lock. A lost
        connection is a retryable :class:`PeerUnavailableError` (nothing was committed)."""
        with self._lock:
            db = self._connection()
            assert self._raw is not None
            try:
                with self._raw.transaction():
                    if lock is not None:
                        db.execute("SELECT pg_advisory_xact_lock(hashtext(?))", (lock,))
                    yield db
            except psycopg.OperationalError as exc:
                raise self._unreachable(exc) from exc

    @contextmanager
    def migration_lock(self) -> Iterator[None]:
        """A session-level advisory lock, taken before the transaction begins: a transaction
        that began before another instance's migration committed would still resolve the
        schema's tables from its stale catalog cache."""
        with self._lock:
            db = self._connection()
            db.execute("SELECT pg_advisory_lock(hashtext('gta2 schema'))")
            try:
                yield
            finally:
                db.execute("SELECT pg_advisory_unlock(hashtext('gta2 schema'))")

    def schema_version(self, db: Connection) -> int:
        if db.execute("SELECT to_regclass('gta2_schema')").fetchone()[0] is None:
            return 0
        row = db.execute("SELECT MAX(version) FROM gta2_schema").fetchone()
        return int(row[0] or 0)

    def set_schema_version(self, db: Connection, version: int) -> None:
        db.execute("CREATE TABLE IF NOT EXISTS gta2_schema (version INTEGER NOT NULL)")
        db.execute("DELETE FROM gta2_schema")
        db.execute("INSERT INTO gta2_schema (version) VALUES (?)", (version,))

    def close(self) -> None:
        with self._lock:
            if self._raw is not None:
                self._raw.close()
