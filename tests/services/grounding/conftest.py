"""Rendered scenes shared by the grounding tests (real MuJoCo; rendered once per session).

The simulator's ground truth (keypoints, axes, interpenetrating bodies) is read here, for the
tests only; the grounder sees nothing but the observation.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pytest

from common.contracts.observation import Observation
from common.contracts.robot import ResetRequest
from services.sim_robot.sim import SimRobot

SEEDS = (0, 1, 2, 3, 4)
PENETRATION_M = 0.003


@dataclass(frozen=True)
class Rendered:
    """One scene as the camera saw it, with the simulator's answers."""

    scene: str
    seed: int
    observation: Observation
    keypoints: dict[str, np.ndarray]
    axes: dict[str, np.ndarray]
    faulty_bodies: frozenset[str]
    """Free bodies that interpenetrate another body after settling (a scene fault)."""


def _faulty_bodies(robot: SimRobot) -> frozenset[str]:
    model, data = robot.model, robot.data
    free = {int(b) for b in robot.scene.free_bodies()}
    found = set()
    for i in range(data.ncon):
        contact = data.contact[i]
        if contact.dist >= -PENETRATION_M:
            continue
        for geom in (contact.geom1, contact.geom2):
            body = int(model.geom_bodyid[geom])
            if body in free:
                found.add(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body))
    return frozenset(found)


class Renders:
    """Renders (scene, seed) on first request and keeps it."""

    def __init__(self, robot: SimRobot) -> None:
        self.robot = robot
        self._cache: dict[tuple[str, int], Rendered] = {}

    def get(self, scene: str, seed: int) -> Rendered:
        key = (scene, seed)
        if key not in self._cache:
            robot = self.robot
            robot.reset(ResetRequest(scene=scene, seed=seed))
            self._cache[key] = Rendered(
                scene=scene,
                seed=seed,
                observation=robot.observe(),
                keypoints=robot.scene.ground_truth_keypoints(),
                axes=robot.scene.ground_truth_axes(),
                faulty_bodies=_faulty_bodies(robot),
            )
        return self._cache[key]


@pytest.fixture(scope="session")
def renders():
    with SimRobot() as robot:
        yield Renders(robot)
