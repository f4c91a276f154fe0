"""Recordings written in a child process that is replaced after a number of them.

rerun-sdk 0.41 never frees the stream a blueprint is sent through: two threads and the
blueprint's data stay behind for every recording written, which grew the viz service from
0.5 to 3.9 GB over 300 runs (``tests/benchmarks/bench_load.py``). A writer process that
exits after ``recordings_per_process`` recordings takes that with it.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from common.runtime.lifetime import tie_to_parent
from services.viz.recording import RunRecord, write_recording


class RecordingWriter:
    """Writes one run's recording at a time, in a child process recycled every
    ``recordings_per_process`` recordings; the child ends with this process."""

    def __init__(self, recordings_per_process: int) -> None:
        self._pool = ProcessPoolExecutor(
            max_workers=1,
            max_tasks_per_child=recordings_per_process,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=tie_to_parent,
        )

    def write(
        self,
        record: RunRecord,
        directory: Path,
        *,
        max_points: int,
        robot_description: Path | None = None,
    ) -> Path:
        """:func:`~services.viz.recording.write_recording` in the writer process."""
        return self._pool.submit(
            write_recording,
            record,
            directory,
            max_points=max_points,
            robot_description=robot_description,
        ).result()

    def close(self) -> None:
        """Wait for the recording being written, then end the writer process."""
        self._pool.shutdown(wait=True)
