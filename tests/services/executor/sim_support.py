"""Test support: groundings from the simulator's ground truth, and running fixtures on it.

Only tests read ground truth; the pipeline's Vision Module never does.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from common.geometry import pose_to_arrays
from common.schema.grounding import Evidence, GroundedAxis, GroundedKeypoint, Grounding
from common.schema.program import Program
from common.schema.robot import RobotState
from common.schema.skill import LiftedSkill, ParameterAssignment
from services.compiler.compile import compile_program

FIXTURES = Path(__file__).resolve().parent / "fixtures"
TRUTH = Evidence(method="edit", note="simulator ground truth (test only)")


def _owner(name: str, labels: list[str]) -> str | None:
    """The scene label whose words start the keypoint name (longest match)."""
    matches = [label for label in labels
               if name.startswith(label.lower().replace(" ", "_") + "_")]
    return max(matches, key=len) if matches else None


def ground_truth_grounding(scene, state: RobotState) -> Grounding:
    """Every ground-truth keypoint and axis of ``scene`` plus the robot's eef features."""
    labels = [obj.label for obj in scene.objects]
    keypoints = {
        name: GroundedKeypoint(
            position=tuple(float(v) for v in point), object=_owner(name, labels), evidence=TRUTH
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
            vector=tuple(float(v) for v in unit), object=_owner(inner, labels), evidence=TRUTH
        )
    for index, letter in enumerate("xyz"):
        axes[f"eef_{letter}"] = GroundedAxis(
            vector=tuple(float(v) for v in rotation[:, index]),
            evidence=Evidence(method="robot_state"),
        )
    return Grounding(keypoints=keypoints, axes=axes)


def load_fixture(name: str) -> dict:
    """``fixtures/<name>.json``: scene, seed, lifted_skill, parameters."""
    return json.loads((FIXTURES / f"{name}.json").read_text())


def compile_fixture(fixture: dict, scene, state: RobotState) -> Program:
    """Compile a fixture's skill with a grounding taken from the simulator."""
    return compile_program(
        LiftedSkill.model_validate(fixture["lifted_skill"]),
        ParameterAssignment.model_validate(fixture["parameters"]),
        ground_truth_grounding(scene, state),
    )
