"""The bus keeps large payload buffers in the heap: applied once per process, on glibc."""

from __future__ import annotations

import platform

import pytest

from common.runtime.allocator import keep_large_buffers

GLIBC = platform.system() == "Linux" and platform.libc_ver()[0] == "glibc"


@pytest.mark.skipif(not GLIBC, reason="mallopt is glibc's")
def test_glibc_takes_the_large_buffer_settings_once_per_process():
    assert keep_large_buffers() is True
    assert keep_large_buffers() is True
    assert keep_large_buffers.cache_info().misses == 1


def test_opening_a_bus_applies_them(deployment):
    keep_large_buffers.cache_clear()
    with deployment.bus():
        assert keep_large_buffers.cache_info().currsize == 1
