"""Viz service: keeps one rerun recording per run, ``<data_dir>/recordings/<run_id>.rrd``.

Subscribes to every run's announcements (``run/*/<stage>``), failures (``run/*/error/*``) and
feedback (``run/*/feedback/*``); each marks the run for a debounced rewrite of its recording
from the store (the source of truth), done on a worker thread. On start it catches up: every
run whose recording is missing or older than its newest record is rewritten. With
``viz.stream_to`` set it also streams to that live viewer, telemetry included
(``run/*/telemetry``). Publishes nothing; serves only its health.
"""

from __future__ import annotations

import argparse
import threading
from pathlib import Path

from common.contracts.artifact import ErrorRecord, Feedback
from common.contracts.errors import Gta2Error
from common.contracts.messages import ArtifactAnnouncement, TelemetryBatch
from common.runtime.bus import Bus
from common.runtime.recordings import is_stale, remove_partials
from common.runtime.service import Service, run_service
from common.runtime.settings import Settings
from common.runtime.store_client import StoreClient
from services.viz.arm import load_arm
from services.viz.live import LiveStreams, viewer_address
from services.viz.source import ArtifactCache, load_record
from services.viz.worker import RunWorker
from services.viz.writer import RecordingWriter

CATCH_UP_LIMIT = 10_000
"""Most runs looked at on start (newest first)."""
CATCH_UP_RETRY_S = 2.0


class VizService(Service):
    """Rerun recordings of every run, rebuilt from the store; optional live viewer stream."""

    name = "viz"

    def __init__(
        self, settings: Settings, instance: str | None = None, directory: Path | None = None
    ) -> None:
        super().__init__(settings, instance)
        viz = settings.viz
        self.directory = directory or settings.recordings_dir
        self.cache = ArtifactCache()
        self.writer: RecordingWriter | None = None
        self.worker = RunWorker(self.rewrite, quiet_s=viz.debounce_s, max_delay_s=viz.max_delay_s)
        self.live: LiveStreams | None = None
        arm = load_arm(viz.robot_description)  # a bad description stops the service, by name
        if viz.stream_to:
            viewer_address(viz.stream_to)  # a bad URL stops the service at start, by name
            self.live = LiveStreams(viz.stream_to, max_points=viz.point_cloud_max_points, arm=arm)
        self._live_runs: set[str] = set()
        self._catch_up_thread: threading.Thread | None = None
        self.store: StoreClient | None = None

    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        parser.add_argument(
            "--recordings",
            type=Path,
            help="directory of the .rrd files (default: <data_dir>/recordings)",
        )

    @classmethod
    def from_arguments(cls, settings: Settings, args: argparse.Namespace) -> VizService:
        return cls(settings, instance=args.instance, directory=args.recordings)

    def health_detail(self) -> dict[str, str]:
        detail = {
            "recordings": str(self.directory),
            "enabled": str(self.settings.viz.enabled),
            "written": str(self.worker.rewrites),
            "failed": str(self.worker.failures),
        }
        if self.live is not None:
            detail |= {
                "stream_to": self.live.url,
                "live_sent": str(self.live.sent),
                "live_dropped": str(self.live.dropped),
            }
        return detail

    def queue_depth(self) -> int:
        return self.worker.pending()

    # --- wiring -------------------------------------------------------------------------
    def setup(self, bus: Bus) -> None:
        self.store = StoreClient(bus, patience_s=10.0)
        if not self.settings.viz.enabled:
            self.log.info("viz.enabled is false: no recordings are written")
            return
        self.directory.mkdir(parents=True, exist_ok=True)
        self.writer = RecordingWriter(self.settings.viz.recordings_per_process)
        self.worker.start()
        if self.live is not None:
            self.live.start()

    @property
    def recording(self) -> bool:
        """True when recordings are written (the subscriptions are declared only then)."""
        return self.settings.viz.enabled

    def on_error(self, error: ErrorRecord, _key: str) -> None:
        """Handler of ``run/*/error/*`` (manifest): the run's recording is stale."""
        self.worker.mark(error.run_id)

    def on_feedback(self, feedback: Feedback, _key: str) -> None:
        """Handler of ``run/*/feedback/*`` (manifest): the run's recording is stale."""
        self.worker.mark(feedback.run_id)

    def on_run_message(self, message: ArtifactAnnouncement | TelemetryBatch, _key: str) -> None:
        # A Zenoh callback: remember and enqueue, never write here.
        if isinstance(message, TelemetryBatch):
            if self.live is not None:
                self.live.push(message)
                if message.run_id not in self._live_runs:  # first sight: send its records too
                    self._live_runs.add(message.run_id)
                    self.worker.mark(message.run_id)
            return
        if message.artifact is not None:
            self.cache.put(message.artifact)
        self.worker.mark(message.header.run_id)

    def catch_up(self) -> None:
        """Rewrite every recording that is missing or older than its run's newest record.

        The scan runs on a thread of its own and is repeated until the store answers, so a
        viz that starts before the store still catches up.
        """
        if not self.settings.viz.enabled or self.store is None:
            return
        removed = remove_partials(self.directory)
        if removed:
            self.log.info("removed %d half-written recording(s)", removed)
        self._catch_up_thread = threading.Thread(
            target=self._catch_up_until_done, name="viz-catch-up", daemon=True
        )
        self._catch_up_thread.start()

    def _catch_up_until_done(self) -> None:
        while not self.stopping:
            try:
                self._scan()
                return
            except Gta2Error as exc:
                self.log.warning("catch-up failed (%s); retrying in %.0f s", exc, CATCH_UP_RETRY_S)
                self._stop.wait(CATCH_UP_RETRY_S)

    def _scan(self) -> None:
        assert self.store is not None
        runs = self.store.runs(limit=CATCH_UP_LIMIT).runs
        stale = [r.run_id for r in runs if is_stale(self.store.run(r.run_id), self.directory)]
        for run_id in reversed(stale):  # oldest first
            self.worker.mark(run_id, at=0.0)
        self.log.info("catch-up: %d of %d recording(s) to write", len(stale), len(runs))

    def teardown(self) -> None:
        if self._catch_up_thread is not None:
            self._catch_up_thread.join(timeout=10.0)
        self.worker.stop()
        if self.writer is not None:
            self.writer.close()
        if self.live is not None:
            self.live.stop()

    # --- work (worker thread) -----------------------------------------------------------
    def rewrite(self, run_id: str) -> None:
        """Rebuild one run's recording from the store (and update the live viewer)."""
        assert self.store is not None
        record = load_record(self.store, run_id, self.cache)
        assert self.writer is not None
        path = self.writer.write(
            record,
            self.directory,
            max_points=self.settings.viz.point_cloud_max_points,
            robot_description=self.settings.viz.robot_description,
        )
        self.log.info("wrote %s (%d artifacts)", path.name, len(record.artifacts))
        if self.live is not None:
            self._live_runs.add(run_id)
            self.live.push(record)


def main() -> int:
    """``python -m services.viz``."""
    return run_service(VizService)
