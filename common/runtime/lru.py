"""A small thread-safe least-recently-used cache."""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

K = TypeVar("K", bound=Hashable)
V = TypeVar("V")


class LruCache(Generic[K, V]):
    """Keeps the ``size`` most recently used values; ``get_or_create`` builds a missing one
    outside the lock (two threads may build the same value once each; the first one wins)."""

    def __init__(self, size: int) -> None:
        if size < 1:
            raise ValueError(f"cache size must be ≥ 1, got {size}")
        self.size = size
        self._items: OrderedDict[K, V] = OrderedDict()
        self._lock = threading.Lock()

    def get_or_create(self, key: K, factory: Callable[[], V]) -> V:
        found = self.get(key)
        if found is not None:
            return found
        value = factory()
        with self._lock:
            value = self._items.get(key, value)
            self._keep(key, value)
        return value

    def get(self, key: K) -> V | None:
        """The value of ``key`` if kept (it becomes the most recent), else None."""
        with self._lock:
            if key not in self._items:
                return None
            self._items.move_to_end(key)
            return self._items[key]

    def put(self, key: K, value: V) -> None:
        """Keep ``value`` as the most recent one of ``key``."""
        with self._lock:
            self._keep(key, value)

    def _keep(self, key: K, value: V) -> None:
        """(Under the lock.) ``value`` becomes the most recent; the oldest beyond ``size`` go."""
        self._items[key] = value
        self._items.move_to_end(key)
        while len(self._items) > self.size:
            self._items.popitem(last=False)

    def __len__(self) -> int:
        with self._lock:
            return len(self._items)
