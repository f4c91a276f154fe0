"""glibc's malloc tuned for a service process that moves megabyte payloads over the bus
(:func:`common.runtime.service.run_service` applies it).

With glibc's defaults a buffer over 128 KiB (msgpack's packing buffer of an observation,
the bytes a reply is read into) is a fresh ``mmap`` each time, and so is the heap top that
a free trims away: every page of every such buffer is then faulted in anew. Encoding a
640×480 observation (3.4 MB) with :func:`common.contracts.codec.encode` took 4.5 ms that way
on the project's machine, against 0.43 ms with the buffers kept; ``bench_bus.py`` times a
1 MiB one over the bus.

Kept buffers fragment the heap: a service that builds many large arrays (the grounding
service's point clouds) keeps the freed pages between live ones resident.
:func:`release_free_memory`, which :class:`~common.runtime.service.Service` calls every
``memory_release_every_s``, hands those pages back.
"""

from __future__ import annotations

import ctypes
import functools
import logging

log = logging.getLogger(__name__)

MMAP_THRESHOLD_BYTES = 32 << 20
"""Allocations up to this size come from the heap (glibc's largest allowed on 64-bit)."""
TRIM_THRESHOLD_BYTES = 64 << 20
"""Free memory at the heap top is given back to the system only beyond this much."""
ARENAS = 2
"""Heaps (arenas) the threads of a process share. glibc's default is 8 per core, each keeping
up to :data:`TRIM_THRESHOLD_BYTES` free: the grounding service grew from 0.8 to 2.3 GB over
260 runs that way, against 0.5 to 1.2 GB with two (``tests/benchmarks/bench_load.py``)."""

_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
_M_ARENA_MAX = -8


@functools.cache
def keep_large_buffers() -> bool:
    """Keep large buffers in the heap for this process (applied once; it is the process's
    allocator). True where it applied; False where the C library has no ``mallopt`` (not
    glibc) or refused, which costs speed only."""
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    mallopt.restype = ctypes.c_int
    applied = all(
        mallopt(option, value)
        for option, value in (
            (_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES),
            (_M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES),
            (_M_ARENA_MAX, ARENAS),
        )
    )
    if not applied:
        log.debug("mallopt refused the large-buffer settings; payloads copy onto fresh pages")
    return applied


def release_free_memory() -> bool:
    """Give the free pages of every heap of this process back to the system (glibc's
    ``malloc_trim(0)``, which also releases whole free pages inside a heap, not only at its
    top). True where pages were released; False where none were or the C library has no
    ``malloc_trim``."""
    try:
        malloc_trim = ctypes.CDLL(None).malloc_trim
    except (OSError, AttributeError):
        return False
    malloc_trim.argtypes = (ctypes.c_size_t,)
    malloc_trim.restype = ctypes.c_int
    return bool(malloc_trim(0))
