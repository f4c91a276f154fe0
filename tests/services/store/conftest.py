"""Shared fixtures of the store tests (real SQLite files)."""

from __future__ import annotations

import pytest

from services.store.db import StoreDB


@pytest.fixture
def db(tmp_path):
    """A store file of its own, closed after the test."""
    store = StoreDB(tmp_path / "store.sqlite3")
    yield store
    store.close()
