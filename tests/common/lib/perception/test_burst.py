"""A burst of frames fused into one observation: depth filtered, missed detections recovered.
Synthetic frames for the rules; the simulator's realistic sweep scene for the effect."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from common.contracts.robot import ResetRequest
from common.lib.perception.burst import (
    BURST_FRAMES,
    UNSETTLED_FRAMES,
    fuse_burst,
    settled,
    take_burst,
)
from services.sim_robot.sim import SimRobot
from tests.support.samples import observation_sample


def frame(depth: float, segments: dict[str, tuple[slice, slice]]):
    """A 48×64 frame at uniform ``depth`` whose detections are the given boxes."""
    base = observation_sample()
    segmentation = np.zeros((48, 64), np.int32)  # all table
    labels = {0: "table"}
    for segment_id, (label, box) in enumerate(segments.items(), start=1):
        segmentation[box] = segment_id
        labels[segment_id] = label
    depth_m = np.full((48, 64), depth, np.float32)
    return base.model_copy(
        update={"depth_m": depth_m, "segmentation": segmentation, "labels": labels}
    )


def test_one_frame_is_returned_unchanged():
    only = observation_sample()
    assert fuse_burst([only]) is only
    with pytest.raises(ValueError, match="at least one frame"):
        fuse_burst([])


def test_a_burst_takes_more_frames_only_where_its_frames_disagree_on_a_kind():
    cup, ball = (slice(5, 15), slice(5, 15)), (slice(30, 40), slice(40, 50))
    steady = [frame(1.0, {"cup": cup, "red ball": ball}) for _ in range(BURST_FRAMES)]
    steady[1].labels[2] = "ball"  # another colour word: the same kind, the same count
    assert settled(steady)
    assert len(take_burst(iter(steady).__next__)) == BURST_FRAMES

    both = frame(1.0, {"cup": cup, "ball": ball})
    missed = frame(1.0, {"cup": cup})
    taken = [missed, both, both, *[both] * UNSETTLED_FRAMES, missed]
    assert not settled(taken[:BURST_FRAMES])
    burst = take_burst(iter(taken).__next__)
    assert len(burst) == BURST_FRAMES + UNSETTLED_FRAMES


def test_an_object_one_frame_missed_is_listed_once():
    cup = (slice(5, 15), slice(5, 15))
    ball = (slice(30, 40), slice(40, 50))
    frames = [frame(1.0, {"cup": cup}), frame(1.0, {"cup": cup, "ball": ball})]
    frames[0].segmentation[ball] = -1  # what the detector missed is unlabelled
    fused = fuse_burst(frames)
    assert sorted(fused.labels.values()) == ["ball", "cup", "table"]
    ball_id = next(i for i, label in fused.labels.items() if label == "ball")
    assert (fused.segmentation[ball] == ball_id).all()


def test_a_mask_grown_in_another_frame_is_the_same_object():
    """A small object eroded in one frame and dilated in the next is listed once."""
    eroded, dilated = (slice(12, 14), slice(12, 14)), (slice(8, 18), slice(8, 18))
    frames = [frame(1.0, {"trash": eroded, "cup": (slice(30, 40), slice(5, 15))})]
    frames.append(frame(1.0, {"trash": dilated}))
    for f in frames:
        f.segmentation[f.segmentation == 0] = -1
    assert sorted(fuse_burst(frames).labels.values()) == ["cup", "table", "trash"]


def test_a_piece_another_frame_saw_beside_a_listed_one_is_listed_too():
    """Trash pieces of 10 px lie a few pixels apart: one the listing frame missed, seen 2 px
    beside a listed piece in another frame, is an object of its own (it used to be taken
    for the listed piece's wandering edge and dropped)."""
    listed, beside = (slice(10, 20), slice(10, 20)), (slice(10, 20), slice(22, 32))
    frames = [
        frame(1.0, {"trash": listed, "cup": (slice(30, 40), slice(40, 50))}),
        frame(1.0, {"trash": beside}),
    ]
    for f in frames:
        f.segmentation[f.segmentation == 0] = -1
    fused = fuse_burst(frames)
    assert sorted(fused.labels.values()) == ["cup", "table", "trash", "trash"]
    pieces = [fused.segmentation == i for i, n in fused.labels.items() if n == "trash"]
    assert sorted(int(m[beside].sum()) for m in pieces) == [0, 100]


def _fused_mask(frames, label: str) -> np.ndarray:
    fused = fuse_burst(frames)
    ids = [i for i, name in fused.labels.items() if name == label]
    assert len(ids) == 1, fused.labels
    return fused.segmentation == ids[0]


def test_a_sliver_left_by_erosion_in_the_listing_frame_does_not_set_the_mask():
    """The frame listing most objects eroded a thin nut to a sliver; the other frames drew
    it whole (eroded and dilated by a pixel): the fused mask is the middle one, not the
    sliver (it used to be the sliver: a 7× larger mask was taken for a merge)."""
    sliver, whole = (slice(20, 22), slice(20, 24)), (slice(16, 26), slice(16, 28))
    smaller, larger = (slice(17, 25), slice(17, 27)), (slice(15, 27), slice(15, 29))
    cup = (slice(30, 40), slice(40, 50))
    frames = [
        frame(1.0, {"nut": sliver, "cup": cup}),
        frame(1.0, {"nut": smaller}),
        frame(1.0, {"nut": larger}),
    ]
    expected = np.zeros((48, 64), bool)
    expected[smaller] = True
    assert np.array_equal(_fused_mask(frames, "nut"), expected)
    assert _fused_mask(frames[:2], "nut")[whole].sum() >= 80  # two frames: the larger one


def test_a_detection_merging_two_listed_objects_does_not_grow_either():
    """Two touching pieces listed apart in one frame and merged in another keep their own
    masks."""
    left, right = (slice(10, 20), slice(10, 20)), (slice(10, 20), slice(20, 30))
    merged = (slice(10, 20), slice(10, 30))
    frames = [frame(1.0, {"trash": left, "trash ": right}), frame(1.0, {"trash": merged})]
    frames[0].labels = {0: "table", 1: "trash", 2: "trash"}
    fused = fuse_burst(frames)
    areas = sorted(
        int((fused.segmentation == i).sum()) for i, n in fused.labels.items() if n == "trash"
    )
    assert areas == [100, 100]


def test_depth_is_the_median_of_the_returns_and_a_lone_return_is_no_surface():
    frames = [frame(1.0, {}), frame(1.02, {}), frame(3.0, {})]
    for f in frames[1:]:
        f.depth_m[0, 0] = 0.0
    fused = fuse_burst(frames)
    assert fused.depth_m[5, 5] == pytest.approx(1.02)
    assert fused.depth_m[0, 0] == 0.0  # returned in one frame of three


@pytest.mark.parametrize("count", [2, 3, 4, 5])
def test_fused_depth_is_numpys_median_of_the_returns(count):
    """Odd and even numbers of returns per pixel (two middle values averaged), misses left
    out: the values np.nanmedian gives."""
    rng = np.random.default_rng(count)
    frames = [frame(1.0, {}) for _ in range(count)]
    for f in frames:
        f.depth_m[:] = np.where(rng.random(f.depth_m.shape) < 0.3, 0.0, rng.uniform(0.4, 2.0))
    stack = np.stack([f.depth_m for f in frames]).astype(np.float64)
    with warnings.catch_warnings():  # pixels that no frame returned: all-NaN slices
        warnings.simplefilter("ignore", RuntimeWarning)
        expected = np.nanmedian(np.where(stack > 0, stack, np.nan), axis=0)
    enough = (stack > 0).sum(axis=0) >= 2
    fused = fuse_burst(frames).depth_m
    assert np.array_equal(fused[enough], expected[enough].astype(np.float32))
    assert (fused[~enough] == 0).all()


def test_rgb_noise_falls_with_the_burst():
    rng = np.random.default_rng(1)
    frames = [
        observation_sample().model_copy(
            update={"rgb": np.clip(128 + rng.normal(0, 8, (48, 64, 3)), 0, 255).astype(np.uint8)}
        )
        for _ in range(BURST_FRAMES)
    ]
    single = float(np.std(frames[0].rgb.astype(float)))
    assert float(np.std(fuse_burst(frames).rgb.astype(float))) < 0.75 * single


def test_a_burst_lists_the_sweep_trash_a_single_frame_misses():
    """Realistic sweep scenes: small trash pieces missed in single frames are found by the
    burst (counted over a few seeds, so the test does not hang on one draw)."""
    single_seen = fused_seen = 0
    with SimRobot() as robot:
        for seed in (11, 12, 13, 14):
            robot.reset(ResetRequest(scene="sweep", seed=seed, condition="realistic"))
            frames = [robot.observe() for _ in range(BURST_FRAMES)]
            single_seen += sum("trash" in label for label in frames[0].labels.values())
            fused_seen += sum("trash" in label for label in fuse_burst(frames).labels.values())
    assert fused_seen > single_seen


def test_an_eroded_merge_beside_a_dilated_neighbour_grows_neither():
    """Two touching blocks: the frame listing most objects draws the left one dilated by
    3 px and the right one eroded by a pixel; two frames merge them, eroded. The merged
    masks lie mostly on the left block's listed mask, so they are no mask of the right one
    (taken for it, as the median of its three, they made one long block of the two)."""
    left, right = (slice(7, 24), slice(7, 24)), (slice(11, 20), slice(21, 30))
    merged = (slice(12, 19), slice(12, 29))
    cup = (slice(30, 40), slice(40, 50))
    frames = [frame(1.0, {"block": left, "block ": right, "cup": cup})]
    frames[0].labels = {0: "table", 1: "block", 2: "block", 3: "cup"}
    frames += [frame(1.0, {"block": merged}), frame(1.0, {"block": merged})]
    fused = fuse_burst(frames)
    areas = sorted(
        int((fused.segmentation == i).sum()) for i, n in fused.labels.items() if n == "block"
    )
    assert areas == [9 * 9, 17 * 17 - 3 * 9], areas  # as listed (the right one drawn over)
