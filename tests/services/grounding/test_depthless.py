"""An object whose mask has no depth returns (a black nut on a stereo camera) is still placed:
its mask's rays at the range of what lies around it, a nut centred on its bolt's axis; with
nothing around it either, the error says so.

The simulator's ground truth is read here, for the tests only.
"""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.errors import GroundingError
from common.contracts.robot import ResetRequest
from common.lib.perception.burst import BURST_FRAMES, fuse_burst
from common.lib.perception.masks import dilate
from common.lib.perception.pointcloud import SceneCloud
from common.runtime.settings import GroundingSettings
from services.grounding.vision import VisionModule
from services.sim_robot.sim import SimRobot
from tests.services.grounding.helpers import skill_for

NUT = "black nut"
KEYPOINT = "black_nut_top_center"


def _blanked(observation, mask):
    depth = observation.depth_m.copy()
    depth[mask] = 0.0
    return observation.model_copy(update={"depth_m": depth})


def _nut_mask(observation):
    ids = [sid for sid, name in observation.labels.items() if name == NUT]
    return np.isin(observation.segmentation, ids)


def _ground(observation):
    return VisionModule(GroundingSettings()).ground(skill_for([KEYPOINT]), observation).grounding


@pytest.fixture(scope="module")
def nut_scene(renders):
    return renders.get("unscrew_nut", 0)


def test_a_nut_without_depth_is_ranged_from_around_it_and_centred_on_its_bolt(nut_scene):
    observation = _blanked(nut_scene.observation, _nut_mask(nut_scene.observation))
    cloud = SceneCloud(observation).object(NUT)
    assert cloud.ranged and "no depth on its mask" in cloud.ranged and "±" in cloud.ranged
    truth = nut_scene.keypoints[KEYPOINT]
    # the patch stands where the nut is (its front, a nut's radius or so toward the camera)
    assert np.linalg.norm(np.median(cloud.points, axis=0) - truth) < 0.03
    keypoint = _ground(observation).keypoints[KEYPOINT]
    assert np.linalg.norm(np.asarray(keypoint.position)[:2] - truth[:2]) < 0.004
    # the top face's pixels lie on the patch in front of the nut, so above its top
    assert -0.002 < keypoint.position[2] - truth[2] < 0.012
    assert "axis of the bolt" in keypoint.evidence.note
    assert "no depth on its mask" in keypoint.evidence.note


def test_a_nut_with_depth_keeps_its_own_points_and_is_centred_on_its_bolt(nut_scene):
    cloud = SceneCloud(nut_scene.observation).object(NUT)
    assert cloud.ranged == ""
    keypoint = _ground(nut_scene.observation).keypoints[KEYPOINT]
    truth = nut_scene.keypoints[KEYPOINT]
    assert np.linalg.norm(np.asarray(keypoint.position) - truth) < 0.004


def test_with_no_depth_around_the_mask_either_the_error_says_so(nut_scene):
    mask = _nut_mask(nut_scene.observation)
    observation = _blanked(nut_scene.observation, dilate(mask, 12))
    with pytest.raises(GroundingError, match="no depth returns in the view, and too few around"):
        SceneCloud(observation).object(NUT)


def test_a_realistic_black_nut_whose_returns_are_all_lost_is_ranged_from_around_it():
    """Dev seed 2033 under ``realistic``: the burst's 'black nut' mask is a few pixels with
    barely a depth return (one frame's eroded sliver once set the mask, and it had none);
    with every return on the mask lost, as a black nut gives a stereo camera, the nut is
    placed by the depth around it, within the calibration error and the bolt's noise."""
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="unscrew_nut", seed=2033, condition="realistic"))
        observation = fuse_burst([robot.observe() for _ in range(BURST_FRAMES)])
        truth = robot.scene.ground_truth_keypoints()[KEYPOINT]
    mask = _nut_mask(observation)
    assert mask.any()
    blind = _blanked(observation, mask)
    assert SceneCloud(blind).object(NUT).ranged  # placed by what is around it
    keypoint = _ground(blind).keypoints[KEYPOINT]
    assert np.linalg.norm(np.asarray(keypoint.position)[:2] - truth[:2]) < 0.008
    assert abs(keypoint.position[2] - truth[2]) < 0.008
