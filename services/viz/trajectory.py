"""An execution's decimated samples as rerun time series, in bulk (``send_columns``).

The number of log calls depends on the number of series (3 force axes × 2, controllers,
step, gripper), never on the number of samples: each series is one columnar send on the
execution's robot-time timeline.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from common.contracts.outcome import Trajectory
from services.viz import entities as ent

AXIS_COLOURS = ((220, 60, 60), (60, 170, 60), (60, 90, 220))


def series_styles(rec: rr.RecordingStream, labels: list[str]) -> None:
    """Static names and colours of the force series and error series (once per recording)."""
    for root, kind in ((ent.FORCE_MEASURED, "measured"), (ent.FORCE_COMMANDED, "commanded")):
        for name, colour in zip(ent.AXIS_NAMES, AXIS_COLOURS, strict=True):
            rec.log(
                f"{root}/{name}",
                rr.SeriesLines(
                    names=f"F{name} {kind} (N)",
                    colors=colour,
                    widths=1.5 if kind == "measured" else 1.0,
                ),
                static=True,
            )
    for label in labels:
        rec.log(ent.controller_error(label), rr.SeriesLines(names=label), static=True)
    rec.log(ent.STEP, rr.SeriesLines(names="active step"), static=True)
    rec.log(ent.GRIPPER_WIDTH, rr.SeriesLines(names="gripper width (m)"), static=True)


def _send_scalars(
    rec: rr.RecordingStream, path: str, timeline: str, time_s: np.ndarray, values: np.ndarray
) -> None:
    keep = np.isfinite(values)  # NaN: the controller is not active in that sample
    if not keep.any():
        return
    rec.send_columns(
        path,
        indexes=[rr.TimeColumn(timeline, duration=time_s[keep])],
        columns=rr.Scalars.columns(scalars=values[keep].astype(np.float64)),
    )


def _step_events(
    time_s: np.ndarray, steps: np.ndarray, step_names: list[str], previous_step: int | None
) -> tuple[np.ndarray, list[str]]:
    before = np.concatenate([[-1 if previous_step is None else previous_step], steps[:-1]])
    changed = np.flatnonzero(steps != before)
    texts = []
    for index in changed:
        step = int(steps[index])
        name = step_names[step] if 0 <= step < len(step_names) else "?"
        texts.append(f"step {step}: {name}")
    return time_s[changed], texts


def scalar_series(samples: Trajectory, rows: np.ndarray) -> dict[str, np.ndarray]:
    """Entity path → values (rows where ``rows``) of every scalar series of ``samples``."""
    series: dict[str, np.ndarray] = {}
    for root, raw in (
        (ent.FORCE_MEASURED, samples.force_measured),
        (ent.FORCE_COMMANDED, samples.force_commanded),
    ):
        forces = np.asarray(raw, dtype=np.float64)[rows]
        for column, name in enumerate(ent.AXIS_NAMES):
            series[f"{root}/{name}"] = forces[:, column]
    series[ent.STEP] = np.asarray(samples.step_index, dtype=np.float64)[rows]
    series[ent.GRIPPER_WIDTH] = np.asarray(samples.gripper_width_m, dtype=np.float64)[rows]
    for label, errors in samples.errors.items():
        series[ent.controller_error(label)] = np.asarray(errors, dtype=np.float64)[rows]
    return series


def log_samples(
    rec: rr.RecordingStream,
    samples: Trajectory,
    timeline: str,
    step_names: list[str],
    *,
    previous_step: int | None = None,
    keep: np.ndarray | None = None,
) -> int | None:
    """Send every series of ``samples`` (rows where ``keep``) on ``timeline``.

    ``previous_step`` is the step active before these samples (None at the start), so that a
    live stream sent in slices names each step once. Returns the last step index sent.
    """
    rows = np.ones(len(samples.time_s), bool) if keep is None else np.asarray(keep, bool)
    if not rows.any():
        return previous_step
    time_s = np.asarray(samples.time_s, dtype=np.float64)[rows]
    position = np.asarray(samples.tcp_position, dtype=np.float64)[rows]
    # the schema orders quaternions (w, x, y, z); rerun takes (x, y, z, w)
    quat_xyzw = np.asarray(samples.tcp_quaternion, dtype=np.float64)[rows][:, [1, 2, 3, 0]]
    rec.send_columns(
        ent.TCP,
        indexes=[rr.TimeColumn(timeline, duration=time_s)],
        columns=rr.Transform3D.columns(translation=position, quaternion=quat_xyzw),
    )
    for path, values in scalar_series(samples, rows).items():
        _send_scalars(rec, path, timeline, time_s, values)
    steps = np.asarray(samples.step_index)[rows].astype(np.int64)
    event_times, texts = _step_events(time_s, steps, step_names, previous_step)
    if texts:
        rec.send_columns(
            ent.STEP_EVENTS,
            indexes=[rr.TimeColumn(timeline, duration=event_times)],
            columns=rr.TextLog.columns(text=texts, level=["INFO"] * len(texts)),
        )
    return int(steps[-1])


def log_path(rec: rr.RecordingStream, samples: Trajectory, timeline: str) -> None:
    """The TCP path as one line strip, shown from the first sample of the execution on."""
    position = np.asarray(samples.tcp_position, dtype=np.float64)
    if len(position) == 0:
        return
    rec.send_columns(
        ent.TCP_TRAJECTORY,
        indexes=[rr.TimeColumn(timeline, duration=[float(samples.time_s[0])])],
        columns=rr.LineStrips3D.columns(strips=[position], radii=[0.002]),
    )
    rec.log(ent.TCP, rr.TransformAxes3D(axis_length=0.1), static=True)
