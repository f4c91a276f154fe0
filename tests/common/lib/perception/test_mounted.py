"""A button the detector missed is found in the hole it leaves in the microwave's mask; holes
that are not a part on a vertical face (a gap of the host's own colour, a view through a
handle) are not listed. The simulator's microwave scene (ground truth only to check)."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.robot import ResetRequest
from common.lib.perception.burst import BURST_FRAMES, fuse_burst
from common.lib.perception.instances import name_instances
from common.lib.perception.mounted import PART_LABEL, find_missed_parts
from common.lib.perception.pointcloud import backproject
from services.sim_robot.sim import SimRobot


@pytest.fixture(scope="module")
def robot():
    with SimRobot() as sim:
        yield sim


def _observe(robot: SimRobot, seed: int, condition: str):
    robot.reset(ResetRequest(scene="microwave", seed=seed, condition=condition))
    frames = 1 if condition == "ideal" else BURST_FRAMES
    observation = fuse_burst([robot.observe() for _ in range(frames)])
    return observation, robot.scene.ground_truth_keypoints()["start_button_front_center"]


def _without_button(observation):
    """The observation with the detector's button detection dropped (its pixels unlabelled)."""
    button = next(i for i, label in observation.labels.items() if "button" in label)
    segmentation = observation.segmentation.copy()
    mask = segmentation == button
    segmentation[mask] = -1
    labels = {i: label for i, label in observation.labels.items() if i != button}
    return observation.model_copy(update={"segmentation": segmentation, "labels": labels}), mask


def test_a_button_the_detector_missed_is_found_on_the_microwave_front(robot):
    observation, truth = _observe(robot, 2011, "realistic")
    assert "button" not in observation.labels.values()  # the detector missed it all burst
    named = name_instances(observation)
    found = [i for i, label in named.labels.items() if label == PART_LABEL]
    assert len(found) == 1
    points = backproject(named)[named.segmentation == found[0]]
    centre = np.nanmedian(points, axis=0)
    assert np.linalg.norm(centre - truth) < 0.02


def test_a_fully_listed_view_is_unchanged_and_a_dropped_button_comes_back(robot):
    observation, _ = _observe(robot, 2000, "ideal")
    assert find_missed_parts(observation) is observation
    dropped, mask = _without_button(observation)
    found = find_missed_parts(dropped)
    ids = [i for i, label in found.labels.items() if label == PART_LABEL]
    assert len(ids) == 1
    recovered = found.segmentation == ids[0]
    assert (recovered & mask).sum() >= 0.9 * mask.sum()


def test_a_hole_of_the_faces_own_colour_is_not_a_part(robot):
    observation, _ = _observe(robot, 2000, "ideal")
    dropped, mask = _without_button(observation)
    rgb = dropped.rgb.copy()
    microwave = next(i for i, label in dropped.labels.items() if label == "microwave")
    rgb[mask] = np.median(rgb[dropped.segmentation == microwave], axis=0).astype(np.uint8)
    painted = dropped.model_copy(update={"rgb": rgb})
    assert find_missed_parts(painted) is painted
