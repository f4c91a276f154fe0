"""Where a run's time went, stage by stage, read from its artifacts' headers.

Each stage's producer records a :class:`~common.contracts.artifact.StageTiming` in the
provenance: when it started, how long it read its inputs from the store and computed, and
when it sent the commit; the store stamps ``created_at``. Per artifact (seconds):

* ``waited`` — newest input's ``created_at`` → ``started_at``: that input's durable write,
  its announcement, the dispatcher's pending-work query and the worker's queue;
* ``read`` — reading the inputs (the store's reply, its transfer and decoding);
* ``compute`` — the stage's own work;
* ``commit`` — ``sent_at`` → the store's ``created_at``: encoding, transfer and validation;
* ``at`` — the run's request → ``created_at``.

Wall clocks of one host agree; across hosts they must be synchronised (NTP or PTP) for
``waited`` and ``commit`` to mean anything. Artifacts whose producer records no timing (the
request) show ``None`` there.
"""

from __future__ import annotations

import statistics
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from common.contracts.artifact import ArtifactHeader
from common.contracts.stages import STAGES, Stage

PARTS = ("waited_s", "read_s", "compute_s", "commit_s")
"""The parts of a stage's time, in the order they happen."""


@dataclass(frozen=True)
class StageTimes:
    """One artifact's time, split (s; None where its producer recorded no timing)."""

    stage: Stage
    version: int
    at_s: float
    waited_s: float | None = None
    read_s: float | None = None
    compute_s: float | None = None
    commit_s: float | None = None

    @property
    def total_s(self) -> float | None:
        """waited + read + compute + commit (None without timing)."""
        parts = [getattr(self, part) for part in PARTS]
        return None if None in parts else sum(parts)


def run_times(headers: Iterable[ArtifactHeader]) -> list[StageTimes]:
    """Every artifact's times, in commit order (the request's header first, if given)."""
    ordered = sorted(headers, key=lambda h: h.created_at)
    by_version = {(h.stage, h.version): h for h in ordered}
    start = next((h.created_at for h in ordered if h.stage == "request"), None)
    if start is None and ordered:
        start = ordered[0].created_at
    out = []
    for header in ordered:
        at_s = (header.created_at - start).total_seconds() if start is not None else 0.0
        timing = header.provenance.timing
        if timing is None:
            out.append(StageTimes(header.stage, header.version, at_s))
            continue
        inputs = [by_version.get(item) for item in header.inputs.items()]
        ready = max((h.created_at for h in inputs if h is not None), default=timing.started_at)
        out.append(
            StageTimes(
                header.stage,
                header.version,
                at_s,
                waited_s=max(0.0, (timing.started_at - ready).total_seconds()),
                read_s=timing.read_s,
                compute_s=timing.compute_s,
                commit_s=max(0.0, (header.created_at - timing.sent_at).total_seconds()),
            )
        )
    return out


def _ms(value: float | None) -> str:
    return "–" if value is None else f"{value * 1000:.0f}"


def timing_table(times: Sequence[StageTimes]) -> list[str]:
    """A markdown table of :func:`run_times` (milliseconds)."""
    lines = [
        "| stage | at | waited | read | compute | commit |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for row in times:
        parts = " | ".join(_ms(getattr(row, part)) for part in PARTS)
        lines.append(f"| {row.stage} v{row.version} | {_ms(row.at_s)} | {parts} |")
    return lines


def first_times(headers: Iterable[ArtifactHeader]) -> dict[str, dict[str, float]]:
    """The zero-shot chain's times: per stage, the first version's parts and ``at_s`` (s);
    stages without timing left out."""
    return {
        row.stage: {part: getattr(row, part) for part in (*PARTS, "at_s")}
        for row in run_times(headers)
        if row.version == 1 and row.total_s is not None
    }


def median_times(runs: Iterable[dict[str, dict[str, float]]]) -> dict[str, dict[str, float]]:
    """Per stage, the median of each part of :func:`first_times` over ``runs`` (s)."""
    samples: dict[str, dict[str, list[float]]] = {}
    for times in runs:
        for stage, parts in times.items():
            into = samples.setdefault(stage, {})
            for part, value in parts.items():
                into.setdefault(part, []).append(value)
    return {
        stage: {part: statistics.median(values) for part, values in parts.items()}
        for stage, parts in samples.items()
    }


def median_table(medians: dict[str, dict[str, float]]) -> list[str]:
    """A markdown table of :func:`median_times` (ms), in pipeline order."""
    lines = [
        "| stage | waited | read | compute | commit | done at |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for stage in STAGES:
        if stage in medians:
            parts = medians[stage]
            cells = " | ".join(_ms(parts.get(part)) for part in (*PARTS, "at_s"))
            lines.append(f"| {stage} | {cells} |")
    return lines
