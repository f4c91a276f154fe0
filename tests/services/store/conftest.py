"""Shared fixtures of the store tests: each database test runs on a real SQLite file and on a
real PostgreSQL database."""

from __future__ import annotations

import pytest

from services.store.db import StoreDB
from services.store.engines import PostgresEngine, SqliteEngine


@pytest.fixture(params=["sqlite", "postgres"])
def db(request, tmp_path):
    """A store of its own on each backend, closed after the test."""
    if request.param == "postgres":
        engine = PostgresEngine(request.getfixturevalue("postgres").database())
    else:
        engine = SqliteEngine(tmp_path / "store.sqlite3")
    store = StoreDB(engine)
    yield store
    store.close()


@pytest.fixture
def sqlite_db(tmp_path):
    """A store on a SQLite file, for what only SQLite has (WAL, its file)."""
    store = StoreDB(SqliteEngine(tmp_path / "store.sqlite3"))
    yield store
    store.close()
