"""Timing of waypoint sequences: a polyline traversed with a minimum-jerk arc-length profile.

The path starts and ends at rest and passes every waypoint in order; the time spent on each
segment is proportional to its length. Used by PosWaypoint (points or offsets, m) and
AxisWaypoint (angles, rad).
"""

from __future__ import annotations

import numpy as np


def min_jerk(u: float) -> tuple[float, float]:
    """Minimum-jerk scaling ``s(u) = 10u³ − 15u⁴ + 6u⁵`` and ``ds/du`` for u clipped to [0, 1]."""
    u = min(max(u, 0.0), 1.0)
    s = u**3 * (10.0 - 15.0 * u + 6.0 * u * u)
    ds = 30.0 * u * u * (1.0 - u) ** 2
    return s, ds


class PolylineProfile:
    """Reference position and velocity along ``points`` (n×d, first = start) over a duration."""

    def __init__(self, points: np.ndarray, duration_s: float) -> None:
        self.points = np.atleast_2d(np.asarray(points, dtype=float))
        self.duration_s = float(duration_s)
        lengths = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        self._cumulative = np.concatenate(([0.0], np.cumsum(lengths)))
        self.length = float(self._cumulative[-1])

    @property
    def end(self) -> np.ndarray:
        """The last waypoint."""
        return self.points[-1].copy()

    def sample(self, elapsed_s: float) -> tuple[np.ndarray, np.ndarray]:
        """``(position, velocity)`` at ``elapsed_s`` (units of the points, per second)."""
        if self.length <= 0.0 or elapsed_s >= self.duration_s:
            return self.end, np.zeros(self.points.shape[1])
        s_unit, ds_unit = min_jerk(elapsed_s / self.duration_s)
        arc = s_unit * self.length
        speed = ds_unit * self.length / self.duration_s
        index = int(np.searchsorted(self._cumulative, arc, side="right") - 1)
        index = min(max(index, 0), len(self.points) - 2)
        start, stop = self.points[index], self.points[index + 1]
        segment = float(self._cumulative[index + 1] - self._cumulative[index])
        if segment <= 0.0:
            return start.copy(), np.zeros(self.points.shape[1])
        direction = (stop - start) / segment
        return start + direction * (arc - self._cumulative[index]), direction * speed
