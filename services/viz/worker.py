"""The viz's worker thread: debounced per-run rewrites, off the bus threads.

Bus callbacks only :meth:`RunWorker.mark` a run. A marked run is rewritten once it has been
quiet for ``quiet_s`` (a burst of announcements becomes one rewrite), and at the latest
``max_delay_s`` after its first mark, so that a run that keeps changing still gets written.
A rewrite that fails is retried after ``retry_s``.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import KW_ONLY, dataclass, field

from common.contracts.errors import Gta2Error, NotFoundError, RemoteError

log = logging.getLogger(__name__)


@dataclass
class _Dirty:
    first: float
    last: float


@dataclass(eq=False)
class RunWorker:
    """Calls ``rewrite(run_id)``, debounced per run, on one thread."""

    rewrite: Callable[[str], None]
    _: KW_ONLY
    quiet_s: float = 0.3
    max_delay_s: float = 2.0
    retry_s: float = 2.0
    clock: Callable[[], float] = time.monotonic
    rewrites: int = field(default=0, init=False)
    failures: int = field(default=0, init=False)
    _dirty: dict[str, _Dirty] = field(default_factory=dict, init=False)
    _wake: threading.Condition = field(default_factory=threading.Condition, init=False)
    _stopping: bool = field(default=False, init=False)
    _busy: bool = field(default=False, init=False)
    _thread: threading.Thread | None = field(default=None, init=False)

    # --- called from any thread ---------------------------------------------------------
    def mark(self, run_id: str, *, at: float | None = None) -> None:
        """Ask for a rewrite of ``run_id`` (``at``: not before this clock time)."""
        now = self.clock() if at is None else at
        with self._wake:
            dirty = self._dirty.get(run_id)
            if dirty is None:
                self._dirty[run_id] = _Dirty(first=now, last=now)
            else:
                dirty.last = max(dirty.last, now)
            self._wake.notify()

    def pending(self) -> int:
        """Runs waiting for a rewrite."""
        with self._wake:
            return len(self._dirty)

    def idle(self) -> bool:
        """Nothing queued and nothing being done."""
        with self._wake:
            return not self._dirty and not self._busy

    # --- the thread ---------------------------------------------------------------------
    def start(self) -> None:
        """Start the worker thread."""
        self._thread = threading.Thread(target=self._loop, name="viz-worker", daemon=True)
        self._thread.start()

    def stop(self, timeout_s: float = 30.0) -> None:
        """Finish the item in hand, drop the rest (catch-up redoes it), join the thread."""
        with self._wake:
            self._stopping = True
            self._wake.notify()
        if self._thread is not None:
            self._thread.join(timeout=timeout_s)

    def due(self, now: float) -> tuple[list[str], float | None]:
        """Runs due for a rewrite at ``now``, and when the next one falls due (None: none)."""
        ready, next_at = [], None
        for run_id, dirty in self._dirty.items():
            at = min(dirty.last + self.quiet_s, dirty.first + self.max_delay_s)
            if at <= now:
                ready.append(run_id)
            else:
                next_at = at if next_at is None else min(next_at, at)
        return ready, next_at

    def _next_run(self) -> str | None:
        with self._wake:
            while not self._stopping:
                ready, next_at = self.due(self.clock())
                if ready:
                    self._busy = True
                    del self._dirty[ready[0]]
                    return ready[0]
                self._wake.wait(None if next_at is None else max(next_at - self.clock(), 0.0))
            return None

    def _loop(self) -> None:
        while (run_id := self._next_run()) is not None:
            try:
                self._handle(run_id)
            finally:
                with self._wake:
                    self._busy = False

    def _handle(self, run_id: str) -> None:
        try:
            self.rewrite(run_id)
            self.rewrites += 1
        except Exception as exc:
            self.failures += 1
            if _not_found(exc):
                log.warning("run %s has no record in the store (%s); not recorded", run_id, exc)
                return
            log.warning(
                "recording of run %s failed (%s); retrying in %.1f s",
                run_id,
                exc,
                self.retry_s,
                exc_info=not isinstance(exc, Gta2Error),
            )
            self.mark(run_id, at=self.clock() + self.retry_s)


def _not_found(exc: Exception) -> bool:
    return isinstance(exc, NotFoundError) or (
        isinstance(exc, RemoteError) and exc.code == NotFoundError.code
    )
