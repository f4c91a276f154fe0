"""A cup's rim and handle as a detector and a stereo camera give them: the table seen beside
the handle is no floor, a handle the mask lost is found among the unlabelled points beside
the cup, and a handle nobody can see is an error, not the cup's own wall.

The simulator's ground truth is read here, for the tests only.
"""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.errors import GroundingError
from common.contracts.robot import ResetRequest
from common.lib.perception.burst import BURST_FRAMES, fuse_burst
from common.lib.perception.pointcloud import backproject
from common.runtime.settings import GroundingSettings
from services.grounding.vision import VisionModule
from tests.services.grounding.helpers import skill_for

HANDLE, RIM = "cup_handle_center", "cup_rim_center"
BODY_RADIUS_M = 0.036
"""The cup's outer wall radius: the handle is what lies farther than this (+6 mm) from its axis."""


def _ground(observation, features=(HANDLE, RIM)):
    return VisionModule(GroundingSettings()).ground(skill_for(list(features)), observation)


def _handle_pixels(rendered) -> np.ndarray:
    """The cup's pixels whose points lie outside its body, by the simulator's truth."""
    observation = rendered.observation
    cup = [sid for sid, name in observation.labels.items() if name == "cup"]
    points = backproject(observation)
    axis = rendered.keypoints[RIM][:2]
    radial = np.linalg.norm(points[..., :2] - axis, axis=-1)
    return np.isin(observation.segmentation, cup) & (radial > BODY_RADIUS_M + 0.006)


@pytest.fixture(scope="module")
def cup_scene(renders):
    return renders.get("pour", 0)


def test_the_table_beside_a_handle_does_not_make_the_handle_the_rim(renders):
    # realistic seed 10001: beads hide the cup's floor and the cells low enough to be a
    # floor are the table seen between handle and body; the handle's top is then a wall
    robot = renders.robot
    robot.reset(ResetRequest(scene="pour", seed=10001, condition="realistic"))
    observation = fuse_burst([robot.observe() for _ in range(BURST_FRAMES)])
    truth = robot.scene.ground_truth_keypoints()
    keypoints = _ground(observation).grounding.keypoints
    rim, handle = (np.asarray(keypoints[name].position) for name in (RIM, HANDLE))
    assert abs(rim[2] - truth[RIM][2]) < 0.006
    assert np.linalg.norm(handle[:2] - truth[HANDLE][:2]) < 0.012


def test_a_handle_the_mask_lost_is_found_among_the_unlabelled_points(cup_scene):
    lost = _handle_pixels(cup_scene)
    assert lost.sum() > 50
    segmentation = cup_scene.observation.segmentation.copy()
    segmentation[lost] = -1
    observation = cup_scene.observation.model_copy(update={"segmentation": segmentation})
    keypoint = _ground(observation).grounding.keypoints[HANDLE]
    truth = cup_scene.keypoints[HANDLE]
    assert np.linalg.norm(np.asarray(keypoint.position)[:2] - truth[:2]) < 0.01
    assert "outside the detector's mask" in keypoint.evidence.note


def test_a_handle_nobody_sees_is_an_error_not_the_cups_wall(cup_scene):
    hidden = _handle_pixels(cup_scene)
    segmentation = cup_scene.observation.segmentation.copy()
    depth = cup_scene.observation.depth_m.copy()
    segmentation[hidden], depth[hidden] = -1, 0.0
    observation = cup_scene.observation.model_copy(
        update={"segmentation": segmentation, "depth_m": depth}
    )
    with pytest.raises(GroundingError, match=r"no handle visible on 'cup'.*by more than 1 cm"):
        _ground(observation, (HANDLE,))
