"""A service process keeps large payload buffers in the heap: applied once, on glibc. Checked
in a process of its own, since it is the whole process's allocator."""

from __future__ import annotations

import platform
import subprocess
import sys

import pytest

from common.runtime.settings import REPO_ROOT

GLIBC = platform.system() == "Linux" and platform.libc_ver()[0] == "glibc"

PROBE = """
from common.runtime.allocator import keep_large_buffers
print(keep_large_buffers(), keep_large_buffers(), keep_large_buffers.cache_info().misses)
"""


@pytest.mark.skipif(not GLIBC, reason="mallopt is glibc's")
def test_glibc_takes_the_large_buffer_settings_once_per_process():
    out = subprocess.run(
        [sys.executable, "-c", PROBE], cwd=REPO_ROOT, capture_output=True, text=True, check=True
    )
    assert out.stdout.split() == ["True", "True", "1"]


FRAGMENTS = """
import numpy as np
from pathlib import Path
from common.runtime.allocator import keep_large_buffers, release_free_memory

def resident_mib():
    status = Path("/proc/self/status").read_text().splitlines()
    return int(next(l.split()[1] for l in status if l.startswith("VmRSS"))) / 1024

keep_large_buffers()
# 1 MiB arrays come from the heap; every other one freed leaves holes between live ones.
arrays = [np.ones(1 << 17) for _ in range(400)]
del arrays[::2]
before = resident_mib()
released = release_free_memory()
print(released, before - resident_mib())
"""


@pytest.mark.skipif(not GLIBC, reason="malloc_trim is glibc's")
def test_freed_pages_between_live_buffers_go_back_to_the_system():
    out = subprocess.run(
        [sys.executable, "-c", FRAGMENTS], cwd=REPO_ROOT, capture_output=True, text=True, check=True
    )
    released, freed_mib = out.stdout.split()
    assert released == "True"
    assert float(freed_mib) > 150  # of the 200 MiB freed in holes
