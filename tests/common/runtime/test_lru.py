"""The LRU cache keeps the most recent values and builds each missing one once."""

import pytest

from common.runtime.lru import LruCache


def test_keeps_the_most_recently_used():
    cache: LruCache[int, str] = LruCache(2)
    built = []

    def make(key):
        def factory():
            built.append(key)
            return f"v{key}"

        return factory

    assert cache.get_or_create(1, make(1)) == "v1"
    assert cache.get_or_create(2, make(2)) == "v2"
    assert cache.get_or_create(1, make(1)) == "v1"  # hit, and 1 becomes the newest
    cache.get_or_create(3, make(3))  # evicts 2
    assert cache.get_or_create(2, make(2)) == "v2"
    assert built == [1, 2, 3, 2] and len(cache) == 2


def test_rejects_an_empty_cache():
    with pytest.raises(ValueError, match="≥ 1"):
        LruCache(0)
