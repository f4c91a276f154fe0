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
