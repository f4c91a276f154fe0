"""Viz figures: time to write a run's recording from scratch (full-size 640×480 observation,
two executions of N decimated samples each), its size, and the log calls it took.

    .venv/bin/python tests/benchmarks/bench_viz.py [--samples 600 6000 60000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import rerun as rr

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from services.viz.recording import RunLogger, write_recording
from services.viz.scene import depth_to_points
from tests.services.viz.builders import full_run, table_observation
from tests.services.viz.readback import CountingStream


def _log_calls(record, directory: Path) -> int:
    rec = rr.RecordingStream("gta2", recording_id="bench-count")
    rec.set_sinks(rr.FileSink(directory / "count.rrd"))
    counting = CountingStream(rec)
    RunLogger(counting).update(record)
    with rec:
        pass
    return counting.calls


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=int, nargs="+", default=[600, 6000, 60000])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    obs = table_observation(480, 640)
    start = time.perf_counter()
    points = depth_to_points(obs, max_points=100_000)[0]
    print(
        f"depth → point cloud (640×480, ≤100k points): {1e3 * (time.perf_counter() - start):.1f}"
        f" ms, {len(points)} points"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.samples:
            run = full_run(n)
            run.artifacts[1] = run.artifacts[1].model_copy(update={"content": obs})
            record = run.record()
            times = []
            for _ in range(args.repeat):
                start = time.perf_counter()
                path = write_recording(record, Path(tmp))
                times.append(time.perf_counter() - start)
            calls = _log_calls(record, Path(tmp))
            print(
                f"2 executions × {n:>6} samples: write {1e3 * statistics.median(times):7.1f} ms"
                f" (median of {args.repeat}), {path.stat().st_size / 1e6:6.2f} MB, "
                f"{calls} log calls"
            )


if __name__ == "__main__":
    main()
