"""Test support: a Grounding built from the simulator's ground truth (tests only).

The pipeline's Vision Module never reads ground truth; the in-simulator checks of the
heuristic agents use this so that they test the agents' skills and parameters alone.
Objects are matched to keypoint names case-insensitively ("letter block T" owns
``letter_block_t_body_center``).
"""

from __future__ import annotations

import numpy as np

from common.contracts.grounding import Evidence, GroundedAxis, GroundedKeypoint, Grounding
from common.contracts.robot import RobotState
from common.lib.geometry import pose_to_arrays

TRUTH = Evidence(method="edit", note="simulator ground truth (test only)")


def owner(name: str, labels: list[str]) -> str | None:
    """The label whose words start the feature name (longest match, any case)."""
    lowered = name.lower()
    matches = [
        label for label in labels if lowered.startswith(label.lower().replace(" ", "_") + "_")
    ]
    return max(matches, key=len) if matches else None


def truth_grounding(scene, state: RobotState) -> Grounding:
    """Every ground-truth keypoint and axis of ``scene`` plus the robot's eef features."""
    labels = sorted({obj.label for obj in scene.objects})
    keypoints = {
        name: GroundedKeypoint(
            position=tuple(float(v) for v in point), object=owner(name, labels), evidence=TRUTH
        )
        for name, point in scene.ground_truth_keypoints().items()
    }
    position, rotation = pose_to_arrays(state.tcp_pose)
    keypoints["eef_tcp"] = GroundedKeypoint(
        position=tuple(float(v) for v in position), evidence=Evidence(method="robot_state")
    )
    axes = {}
    for name, vector in scene.ground_truth_axes().items():
        inner = name[name.index("(") + 1 : -1]
        unit = np.asarray(vector, dtype=float) / np.linalg.norm(vector)
        axes[name] = GroundedAxis(
            vector=tuple(float(v) for v in unit), object=owner(inner, labels), evidence=TRUTH
        )
    for index, letter in enumerate("xyz"):
        axes[f"eef_{letter}"] = GroundedAxis(
            vector=tuple(float(v) for v in rotation[:, index]),
            evidence=Evidence(method="robot_state"),
        )
    return Grounding(keypoints=keypoints, axes=axes)
