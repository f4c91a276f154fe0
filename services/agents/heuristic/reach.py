"""Whether the arm can bring its TCP, pointing down, to a point (base frame, m).

From the arm's stated geometry (a UR5e: shoulder height d1 = 0.1625 m, upper arm a2 =
0.425 m, forearm a3 = 0.3922 m, wrist offsets d4 = 0.1333 m, d5 = 0.0997 m, d6 = 0.0996 m)
and the gripper's (TCP 0.135 m beyond the flange). Pointing down, the first wrist joint
stands d6 + gripper above the TCP and d5 nearer the base; the shoulder and elbow must reach
it, in the arm's plane (offset d4 from the base axis), with a margin short of the stretched
arm, where the elbow is singular and the controller stalls.
"""

from __future__ import annotations

import numpy as np

SHOULDER_HEIGHT_M = 0.1625
ARM_LENGTH_M = 0.425 + 0.3922
PLANE_OFFSET_M = 0.1333
WRIST_IN_M = 0.0997
WRIST_ABOVE_TCP_M = 0.0996 + 0.135
STRETCH_MARGIN_M = 0.03
"""The elbow stays this far short of straight (m)."""


def shoulder_to_wrist_m(tcp: np.ndarray) -> float:
    """Distance (m) from the shoulder joint to the first wrist joint with the TCP at
    ``tcp`` (base frame) pointing down."""
    radius = float(np.hypot(tcp[0], tcp[1]))
    wrist_radius = max(radius - WRIST_IN_M, 0.0)
    in_plane = np.sqrt(max(wrist_radius**2 - PLANE_OFFSET_M**2, 0.0))
    rise = float(tcp[2]) + WRIST_ABOVE_TCP_M - SHOULDER_HEIGHT_M
    return float(np.hypot(in_plane, rise))


def reachable_from_above(tcp: np.ndarray) -> bool:
    """True when the TCP can point down at ``tcp`` with the elbow comfortably bent."""
    return shoulder_to_wrist_m(tcp) <= ARM_LENGTH_M - STRETCH_MARGIN_M
