"""Stream runs live to a rerun viewer (``viz.stream_to``, a gRPC URL), on a thread of its own.

Each run gets one live recording stream (recording id = run id) with its own
:class:`~services.viz.recording.RunLogger`: an update sends only what is new since the last
one, and telemetry batches go out as they arrive. The rerun SDK blocks while a viewer is
unreachable, so the viewer's port is probed first: while nobody listens, live items are
dropped (the ``.rrd`` files are unaffected) and the runs' streams are forgotten, to be resent
whole once a viewer listens again.
"""

from __future__ import annotations

import logging
import socket
import threading
from collections import OrderedDict, deque
from urllib.parse import urlparse

import rerun as rr

from common.contracts.errors import ConfigError
from common.contracts.messages import TelemetryBatch
from services.viz.arm import ArmModel
from services.viz.recording import (
    APPLICATION_ID,
    RunLogger,
    RunRecord,
    release_dropped_recordings,
)

log = logging.getLogger(__name__)

LiveItem = RunRecord | TelemetryBatch


def viewer_address(url: str) -> tuple[str, int]:
    """(host, port) of a rerun gRPC URL such as ``rerun+http://127.0.0.1:9876/proxy``."""
    parsed = urlparse(url)
    if parsed.scheme not in ("rerun", "rerun+http", "rerun+https") or not parsed.hostname:
        raise ConfigError(
            f"viz.stream_to {url!r} is not a rerun gRPC URL; use "
            "rerun+http://<host>:<port>/proxy (e.g. rerun+http://127.0.0.1:9876/proxy)"
        )
    default = 443 if parsed.scheme == "rerun+https" else 9876
    return parsed.hostname, parsed.port or default


class LiveStreams:
    """One live recording per run (the ``max_runs`` most recent), fed from a queue."""

    def __init__(
        self,
        url: str,
        *,
        max_points: int = 100_000,
        arm: ArmModel | None = None,
        max_runs: int = 4,
        probe_timeout_s: float = 0.5,
    ) -> None:
        self.url = url
        self.address = viewer_address(url)
        self.max_points = max_points
        self.arm = arm
        self.max_runs = max_runs
        self.probe_timeout_s = probe_timeout_s
        self.sent = 0
        self.dropped = 0
        self._streams: OrderedDict[str, RunLogger] = OrderedDict()
        self._queue: deque[LiveItem] = deque()
        self._wake = threading.Condition()
        self._stopping = False
        self._reachable: bool | None = None
        self._thread = threading.Thread(target=self._loop, name="viz-live", daemon=True)

    def start(self) -> None:
        """Start the sending thread."""
        self._thread.start()

    def push(self, item: LiveItem) -> None:
        """Queue a run's current record or a telemetry batch (any thread)."""
        with self._wake:
            self._queue.append(item)
            self._wake.notify()

    def stop(self, timeout_s: float = 10.0) -> None:
        """Stop the thread and close every stream."""
        with self._wake:
            self._stopping = True
            self._wake.notify()
        if self._thread.is_alive():
            self._thread.join(timeout=timeout_s)
        self._forget_all()

    def _loop(self) -> None:
        while True:
            with self._wake:
                while not self._queue and not self._stopping:
                    self._wake.wait()
                if self._stopping:
                    return
                item = self._queue.popleft()
            try:
                self._send(item)
            except Exception:
                log.exception("live stream to %s failed", self.url)
                self._forget_all()

    def _probe(self) -> bool:
        try:
            with socket.create_connection(self.address, timeout=self.probe_timeout_s):
                reachable = True
        except OSError:
            reachable = False
        if reachable != self._reachable:
            if reachable:
                log.info("live viewer at %s is listening", self.url)
            else:
                log.warning(
                    "no live viewer listening at %s; live data is dropped until one "
                    "does (start one with 'gta2 view --live')",
                    self.url,
                )
            self._reachable = reachable
        return reachable

    def _send(self, item: LiveItem) -> None:
        if not self._probe():
            self.dropped += 1
            self._forget_all()
            return
        run_id = item.run_id
        logger = self._stream(run_id)
        if isinstance(item, TelemetryBatch):
            logger.telemetry(item)
        elif logger.update(item):
            logger.rec.send_blueprint(logger.blueprint(item), make_active=True)
        self.sent += 1

    def _stream(self, run_id: str) -> RunLogger:
        logger = self._streams.pop(run_id, None)
        if logger is None:
            rec = rr.RecordingStream(APPLICATION_ID, recording_id=run_id)
            rec.set_sinks(rr.GrpcSink(self.url))
            logger = RunLogger(rec, max_points=self.max_points, arm=self.arm)
            log.info("live stream of run %s to %s", run_id, self.url)
        self._streams[run_id] = logger
        while len(self._streams) > self.max_runs:
            _, oldest = self._streams.popitem(last=False)
            _close(oldest.rec)
            del oldest
            release_dropped_recordings()
        return logger

    def _forget_all(self) -> None:
        while self._streams:
            _, dropped = self._streams.popitem()
            _close(dropped.rec)
            del dropped
        release_dropped_recordings()


def _close(rec: rr.RecordingStream) -> None:
    try:
        rec.flush(timeout_sec=2.0)
    except RuntimeError as exc:  # the viewer went away: what was in flight is lost
        log.info("live stream closed with data in flight: %s", exc)
    rec.disconnect()
