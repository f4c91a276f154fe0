"""Processes that end with the process that started them, however it ends (Linux).

A private deployment (a benchmark's supervisord and its services) must not outlive its client,
even when the client is killed with SIGKILL and runs no clean-up: the kernel's parent-death
signal (``prctl(PR_SET_PDEATHSIG)``) is the one mechanism that still fires then. It survives
``exec``, so ``python -m common.runtime.lifetime PARENT_PID COMMAND…`` sets it and becomes
COMMAND; a service under supervisord sets it for itself (:func:`tie_to_parent`), so that a
supervisord killed outright takes its services with it.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys

PR_SET_PDEATHSIG = 1
"""``prctl`` option: the signal this process gets when its parent thread exits."""


def tie_to_parent(expected_parent: int | None = None, sig: int = signal.SIGTERM) -> bool:
    """Have the kernel send ``sig`` to this process when its parent exits.

    ``expected_parent`` is the parent's pid as the caller knew it: if this process has been
    re-parented already (the parent died before the call), ``sig`` is sent now. Returns False
    where the platform has no parent-death signal (not Linux), True otherwise.
    """
    if not sys.platform.startswith("linux"):
        return False
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_PDEATHSIG, sig, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")
    if expected_parent is not None and os.getppid() != expected_parent:
        os.kill(os.getpid(), sig)
    return True


def tethered_command(command: list[str], parent: int | None = None) -> list[str]:
    """``command`` run so that it gets SIGTERM when ``parent`` (default: this process) exits."""
    return [sys.executable, "-m", __name__, str(parent or os.getpid()), *command]


def main(argv: list[str]) -> int:
    """``python -m common.runtime.lifetime PARENT_PID COMMAND [ARG…]``."""
    if len(argv) < 2 or not argv[0].isdigit():
        sys.stderr.write("usage: python -m common.runtime.lifetime PARENT_PID COMMAND [ARG...]\n")
        return 2
    tie_to_parent(int(argv[0]))
    os.execvp(argv[1], argv[1:])
    return 127  # not reached: execvp raises when it cannot run COMMAND


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
