"""Obstacle heights under finger pads, from the points kept near a grasp's centre, are the
heights a search over the whole scene finds (a crowded realistic scene, real MuJoCo)."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.robot import ResetRequest
from common.lib.perception.burst import BURST_FRAMES, fuse_burst
from common.lib.perception.instances import name_instances
from services.agents.heuristic.measure import NEAR_RADIUS_M, PAD_HALF_M, PALM_HALF_M, SceneMeasure
from services.sim_robot.sim import SimRobot


def whole_scene_height(measure, label, centre, yaw, offsets, half):
    """The highest point under the pads, searched over every obstacle point of the scene."""
    others = measure._others(label, ())
    along = np.array([np.cos(yaw), np.sin(yaw)])
    across = np.array([-along[1], along[0]])
    relative = others[:, :2] - centre
    a, c = relative @ along, relative @ across
    heights = [
        others[(np.abs(a - o) <= half[0]) & (np.abs(c) <= half[1]), 2].max(initial=0.0)
        for o in offsets
    ]
    return float(max(0.0, *heights))


@pytest.fixture(scope="module")
def crowded():
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="separate_objects", seed=5, condition="realistic"))
        frames = [robot.observe() for _ in range(BURST_FRAMES)]
    return SceneMeasure(name_instances(fuse_burst(frames)))


@pytest.mark.parametrize(
    ("offsets", "half"), [((-0.0475, 0.0475), PAD_HALF_M), ((0.0,), PALM_HALF_M)]
)
def test_pads_near_every_object_see_what_the_whole_scene_shows(crowded, offsets, half):
    """Pads around each object's centre and around the midpoints between objects (where
    they come down on the neighbours)."""
    labels = [name for name in crowded.labels if name not in ("table", "robot")]
    centres = [crowded.size(label).center[:2] for label in labels]
    found_something = False
    for label, own in zip(labels, centres, strict=True):
        for centre in [own, *((own + other) / 2 for other in centres)]:
            for yaw in np.linspace(0.0, np.pi, 7):
                near = crowded.obstacle_height(label, centre, yaw, offsets, half_m=half)
                assert near == whole_scene_height(crowded, label, centre, yaw, offsets, half)
                found_something |= near > 0.0
    assert found_something  # the scene is crowded: some pads come down on a neighbour


def test_pads_reaching_past_the_kept_radius_search_the_whole_scene(crowded):
    label = next(name for name in crowded.labels if name not in ("table", "robot"))
    centre = crowded.size(label).center[:2]
    far = (NEAR_RADIUS_M,)  # a pad centred at the edge of the kept disc
    assert crowded.obstacle_height(label, centre, 0.3, far) == whole_scene_height(
        crowded, label, centre, 0.3, far, PAD_HALF_M
    )
