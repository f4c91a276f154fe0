"""Objects sharing a label get one name each: the letter printed on them, else a number."""

from __future__ import annotations

import numpy as np

from common.contracts.base import Pose
from common.contracts.robot import ResetRequest
from common.lib.perception.burst import BURST_FRAMES, fuse_burst
from common.lib.perception.instances import name_instances
from services.sim_robot.sim import SimRobot
from tests.support.samples import observation_sample


def test_unique_labels_are_left_alone():
    observation = observation_sample()
    assert name_instances(observation) is observation


def test_unreadable_instances_are_numbered_left_to_right_in_the_image():
    observation = observation_sample()
    segmentation = np.zeros((48, 64), np.int32)
    segmentation[10:20, 40:50] = 1
    segmentation[10:20, 5:15] = 2
    named = name_instances(
        observation.model_copy(
            update={"segmentation": segmentation, "labels": {0: "table", 1: "trash", 2: "trash"}}
        )
    )
    assert named.labels == {0: "table", 1: "trash 2", 2: "trash 1"}


def test_a_blank_detection_twice_its_kinds_area_is_not_cut_without_letters_to_confirm_it():
    """A small object's mask, eroded or dilated a few pixels, varies in area several times
    over: area alone made phantom trash pieces, so without letters it stays one object."""
    observation = observation_sample()
    segmentation = np.zeros((48, 64), np.int32)
    segmentation[10:20, 2:12] = 1
    segmentation[10:20, 20:30] = 2
    segmentation[30:40, 20:40] = 3
    looking_down = Pose(position=(0.5, 0.0, 0.8), quaternion=(0.0, 1.0, 0.0, 0.0))
    named = name_instances(
        observation.model_copy(
            update={
                "camera_pose": looking_down,
                "segmentation": segmentation,
                "depth_m": np.full((48, 64), 0.8, np.float32),
                "labels": {0: "table", 1: "trash", 2: "trash", 3: "trash"},
            }
        )
    )
    assert sorted(named.labels.values()) == ["table", "trash 1", "trash 2", "trash 3"]
    assert np.array_equal(named.segmentation == 3, segmentation == 3)


def test_two_lettered_blocks_in_one_detection_are_cut_apart_and_read():
    """Two neighbouring letter blocks of the rendered row given as one "block" detection
    come back as two, each named by its own letter."""
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="fix_typo", seed=3))
        seen = robot.observe()
    blocks = {
        i: label.removeprefix("letter block ")
        for i, label in seen.labels.items()
        if label.startswith("letter block ")
    }
    by_column = sorted(blocks, key=lambda i: np.nonzero(seen.segmentation == i)[1].mean())
    first, second = by_column[:2]
    segmentation = seen.segmentation.copy()
    segmentation[segmentation == second] = first
    labels = {i: ("block" if i in blocks else label) for i, label in seen.labels.items()}
    del labels[second]
    named = name_instances(seen.model_copy(update={"segmentation": segmentation, "labels": labels}))
    names = sorted(n for n in named.labels.values() if n.startswith("block"))
    assert names == sorted(f"block {letter}" for letter in blocks.values())


def test_realistic_letter_blocks_are_named_by_their_letters():
    """The realistic detector says only "block"; the names carry the letters the scene
    printed (a block whose letter is unsure keeps a number, never a wrong letter)."""
    read = wrong = 0
    with SimRobot() as robot:
        for seed in (21, 22):
            robot.reset(ResetRequest(scene="fix_typo", seed=seed, condition="realistic"))
            letters = set(robot.scene.letters)
            frames = [robot.observe() for _ in range(BURST_FRAMES)]
            names = name_instances(fuse_burst(frames)).labels.values()
            blocks = [n for n in names if n.startswith("block ")]
            assert len(blocks) == len(set(blocks))
            for name in blocks:
                token = name.split()[-1]
                if token.isalpha():
                    read += 1
                    wrong += token not in letters
    assert wrong == 0 and read >= 6
