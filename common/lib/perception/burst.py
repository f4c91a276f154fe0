"""A burst of frames from a still camera → one observation, as a camera node's temporal
depth filter and a detector's tracker give it.

Depth: per pixel, the median of the frames that returned a depth; a pixel that returned in
fewer than :data:`MIN_RETURNS` frames stays 0 (no return), so a flicker of one frame is not a
surface. RGB: the frames' mean (sensor noise falls by √n). Segments: the frame that listed the
most objects, plus every detection another frame listed over pixels that frame left
unlabelled (an object the detector missed there); labels come from the frame that saw it.
The camera does not move during a burst, so pixels align.
"""

from __future__ import annotations

import warnings

import numpy as np

from common.contracts.observation import Observation

BURST_FRAMES = 3
"""Frames per burst: 0.1 s at 30 Hz; a miss of probability p survives all of them as p³."""

MIN_RETURNS = 2
"""Frames (of a burst of at least this many) that must return a depth for a pixel to count."""

NEW_OBJECT_UNLABELLED = 0.5
"""A later frame's detection is a new object when at least this fraction of its pixels is
unlabelled in the fused segments so far (else it is an object already listed)."""


def fuse_burst(frames: list[Observation]) -> Observation:
    """One observation from ``frames`` of a still camera (the first frame's pose and robot
    state); a single frame is returned unchanged."""
    if not frames:
        raise ValueError("a burst needs at least one frame")
    if len(frames) == 1:
        return frames[0]
    order = sorted(range(len(frames)), key=lambda i: -len(frames[i].labels))
    base = frames[order[0]]
    segmentation = base.segmentation.copy()
    labels = dict(base.labels)
    for index in order[1:]:
        frame = frames[index]
        for segment_id, label in frame.labels.items():
            mask = frame.segmentation == segment_id
            free = mask & (segmentation < 0)
            if not mask.any() or free.sum() < NEW_OBJECT_UNLABELLED * mask.sum():
                continue
            new_id = max(labels, default=-1) + 1
            segmentation[free] = new_id
            labels[new_id] = label
    return base.model_copy(
        update={
            "rgb": _mean_rgb(frames),
            "depth_m": _median_depth(frames),
            "segmentation": segmentation,
            "labels": labels,
        }
    )


def _median_depth(frames: list[Observation]) -> np.ndarray:
    stack = np.stack([f.depth_m for f in frames]).astype(np.float64)
    returned = stack > 0
    with warnings.catch_warnings():  # pixels with no return in any frame: NaN, masked below
        warnings.simplefilter("ignore", RuntimeWarning)
        median = np.nanmedian(np.where(returned, stack, np.nan), axis=0)
    enough = returned.sum(axis=0) >= min(MIN_RETURNS, len(frames))
    return np.where(enough, median, 0.0).astype(frames[0].depth_m.dtype)


def _mean_rgb(frames: list[Observation]) -> np.ndarray:
    mean = np.mean(np.stack([f.rgb for f in frames]).astype(np.float32), axis=0)
    return np.clip(np.rint(mean), 0, 255).astype(np.uint8)
