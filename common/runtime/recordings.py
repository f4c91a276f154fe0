"""Where recordings live and when one is stale (no rerun import: the CLI uses this too).

A recording's modification time is set to the creation time of the newest record (artifact,
error or feedback) it holds, so it is stale exactly when the store has something newer.
Recordings are written beside their final name (``.<run_id>.<pid>.rrd.partial``) and renamed
into place: a reader never sees half a file.
"""

from __future__ import annotations

import contextlib
import os
from datetime import UTC, datetime, timedelta
from pathlib import Path

from common.contracts.errors import NotFoundError
from common.contracts.keys import check_chunk
from common.contracts.messages import RunDetail

PARTIAL_SUFFIX = ".rrd.partial"
_EPOCH = datetime(1970, 1, 1, tzinfo=UTC)


def to_ns(moment: datetime) -> int:
    """A datetime as integer nanoseconds since the epoch (naive means UTC)."""
    aware = moment if moment.tzinfo is not None else moment.replace(tzinfo=UTC)
    return (aware - _EPOCH) // timedelta(microseconds=1) * 1000


def newest_record_ns(detail: RunDetail) -> int:
    """Creation time (ns since the epoch) of the newest artifact, error or feedback of a run."""
    times = [to_ns(h.created_at) for h in detail.artifacts]
    times += [to_ns(e.created_at) for e in detail.errors]
    times += [to_ns(f.created_at) for f in detail.feedback if f.created_at is not None]
    times.append(to_ns(detail.run.created_at))
    return max(times)


def recording_path(directory: Path, run_id: str) -> Path:
    """``<directory>/<run_id>.rrd`` (the run id must be a plain key chunk: no '/')."""
    return Path(directory) / f"{check_chunk(run_id, 'run id')}.rrd"


def partial_path(directory: Path, run_id: str) -> Path:
    """Where this process writes a run's recording before renaming it into place."""
    return Path(directory) / f".{check_chunk(run_id, 'run id')}.{os.getpid()}{PARTIAL_SUFFIX}"


def is_stale(detail: RunDetail, directory: Path) -> bool:
    """True when the run's recording is missing or older than its newest record."""
    path = recording_path(directory, detail.run.run_id)
    try:
        return path.stat().st_mtime_ns < newest_record_ns(detail)
    except FileNotFoundError:
        return True


def existing_recording(directory: Path, run_id: str) -> Path:
    """The recording of ``run_id``; NotFoundError naming the newest recordings otherwise."""
    path = recording_path(directory, run_id)
    if path.is_file():
        return path
    recent = sorted(Path(directory).glob("*.rrd"), key=lambda p: p.stat().st_mtime, reverse=True)[
        :5
    ]
    names = ", ".join(p.stem for p in recent) or "none yet"
    raise NotFoundError(
        f"no recording of run {run_id!r} in {directory}; newest recordings: {names}",
        hint="is the viz service running ('gta2 status')? it writes one per run",
    )


def remove_partials(directory: Path) -> int:
    """Delete half-written recordings of processes that are gone; returns how many."""
    removed = 0
    for partial in Path(directory).glob(f".*{PARTIAL_SUFFIX}"):
        pid_text = partial.name.removesuffix(PARTIAL_SUFFIX).rsplit(".", 1)[-1]
        if pid_text.isdigit() and _process_alive(int(pid_text)):
            continue
        with contextlib.suppress(FileNotFoundError):
            partial.unlink()
            removed += 1
    return removed


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
