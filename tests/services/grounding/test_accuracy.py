"""The geometric grounder on rendered scenes: every keypoint and axis of services/sim_robot/
TASKS.md, seeds 0–4, against the simulator's ground truth (read by the test only).

Targets: keypoints within 1.5 cm, surface normals within 5°, edge tangents within 10°
(edge tangents are signed along +eef x for a tool in hand, as the ground truth is).
"""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.grounding import Grounding
from common.runtime.settings import GroundingSettings
from services.grounding.vision import VisionModule
from services.sim_robot.scenes import SCENES
from tests.services.grounding.conftest import SEEDS
from tests.services.grounding.helpers import skill_for

KEYPOINT_TOLERANCE_M = 0.015
NORMAL_TOLERANCE_DEG = 5.0
TANGENT_TOLERANCE_DEG = 10.0


def angle_deg(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(
        np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))
    )


def ground(rendered) -> Grounding:
    names = sorted(rendered.keypoints) + sorted(rendered.axes)
    module = VisionModule(GroundingSettings())
    return module.ground(skill_for(names), rendered.observation).grounding


@pytest.mark.slow
@pytest.mark.parametrize("scene", sorted(SCENES))
def test_keypoints_and_axes_within_tolerance(renders, scene):
    failures = []
    checked = 0
    for seed in SEEDS:
        rendered = renders.get(scene, seed)
        grounding = ground(rendered)
        for name, truth in rendered.keypoints.items():
            grounded = grounding.keypoints[name]
            error = float(np.linalg.norm(np.array(grounded.position) - truth))
            checked += 1
            assert grounded.evidence.method == "geometric"
            assert grounded.evidence.note and grounded.evidence.n_points > 0
            if error > KEYPOINT_TOLERANCE_M:
                failures.append(f"seed {seed} {name}: {error * 100:.2f} cm")
        for name, truth in rendered.axes.items():
            error = angle_deg(grounding.axes[name].vector, truth)
            limit = (
                NORMAL_TOLERANCE_DEG if name.startswith("surface_normal") else TANGENT_TOLERANCE_DEG
            )
            checked += 1
            if error > limit:
                failures.append(f"seed {seed} {name}: {error:.1f}°")
    assert checked >= len(SEEDS)
    assert not failures, "; ".join(failures)


@pytest.mark.parametrize("scene", sorted(SCENES))
def test_no_scene_settles_with_bodies_inside_each_other(renders, scene):
    """A body generated inside another (a cube inside the drawer) would make its keypoints
    invisible; the simulator must never generate such a scene."""
    faulty = {seed: renders.get(scene, seed).faulty_bodies for seed in SEEDS}
    assert not any(faulty.values()), faulty
