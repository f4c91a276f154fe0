"""Collect the runner's decimated samples into a :class:`Trajectory` and stream them in
batches on ``run/<id>/telemetry`` (a few messages per second, never one per control tick)."""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from common.contracts.messages import TelemetryBatch
from common.contracts.outcome import Trajectory
from services.executor.runner import TelemetrySample

log = logging.getLogger(__name__)


@dataclass(eq=False)
class TrajectoryRecorder:
    """Receives :class:`TelemetrySample`s; ``trajectory()`` returns them as arrays.

    ``publish`` (optional) receives a :class:`TelemetryBatch` every ``batch_size`` samples.
    """

    run_id: str
    step_names: list[str]
    attempt: int = 1
    publish: Callable[[TelemetryBatch], None] | None = None
    batch_size: int = 10
    samples: list[TelemetrySample] = field(default_factory=list, init=False)
    _published: int = field(default=0, init=False)

    def __call__(self, sample: TelemetrySample) -> None:
        self.samples.append(sample)
        if self.publish is not None and len(self.samples) - self._published >= self.batch_size:
            self.flush()

    def flush(self) -> None:
        """Publish the samples not yet sent."""
        if self.publish is None or self._published == len(self.samples):
            return
        batch = TelemetryBatch(
            run_id=self.run_id,
            attempt=self.attempt,
            step_names=self.step_names,
            samples=to_trajectory(self.samples[self._published :]),
        )
        self._published = len(self.samples)
        try:
            self.publish(batch)
        except Exception:
            log.exception("telemetry publish failed; the run goes on")

    def trajectory(self) -> Trajectory:
        """Every sample so far as one trajectory."""
        return to_trajectory(self.samples)


def to_trajectory(samples: list[TelemetrySample]) -> Trajectory:
    """Stack samples into arrays; controllers absent from a sample get NaN there, joints
    are kept when every sample reports the same number."""
    labels = list(dict.fromkeys(label for s in samples for label in s.errors))
    errors = {
        label: np.array([s.errors.get(label, np.nan) for s in samples], dtype=np.float64)
        for label in labels
    }
    return Trajectory(
        time_s=np.array([s.time_s for s in samples], dtype=np.float64),
        step_index=np.array([s.step_index for s in samples], dtype=np.int32),
        tcp_position=np.array([s.tcp_position for s in samples], dtype=np.float64).reshape(-1, 3),
        tcp_quaternion=np.array([s.tcp_quaternion for s in samples], dtype=np.float64).reshape(
            -1, 4
        ),
        force_measured=np.array([s.force_measured for s in samples], dtype=np.float64).reshape(
            -1, 3
        ),
        force_commanded=np.array([s.force_commanded for s in samples], dtype=np.float64).reshape(
            -1, 3
        ),
        gripper_width_m=np.array([s.gripper_width_m for s in samples], dtype=np.float64),
        errors=errors,
        joint_positions=_joint_positions(samples),
    )


def _joint_positions(samples: list[TelemetrySample]) -> np.ndarray | None:
    """(N, J) joints of the samples; None unless every sample has the same J > 0."""
    counts = {len(s.joint_positions) for s in samples}
    if len(counts) != 1 or 0 in counts:
        return None
    return np.array([s.joint_positions for s in samples], dtype=np.float64)
