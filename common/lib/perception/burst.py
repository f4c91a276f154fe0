"""A burst of frames from a still camera → one observation, as a camera node's temporal
depth filter and a detector's tracker give it.

Depth: per pixel, the median of the frames that returned a depth; a pixel that returned in
fewer than :data:`MIN_RETURNS` frames stays 0 (no return), so a flicker of one frame is not a
surface. RGB: the frames' mean (sensor noise falls by √n). Segments: the frame that listed the
most objects, plus every detection another frame made of an object not listed yet (one whose
mask does not mostly cover, nor lie mostly on, a listed object of the same kind: mask edges
wander by a few pixels from frame to frame, and small neighbours of one kind lie that close to
each other); labels come from the frame that saw it; each object's mask is then the
majority of the frames' masks of it around the median one (:func:`_voted`).
The camera does not move during a burst, so pixels align.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable

import numpy as np

from common.contracts.observation import Observation
from common.lib.perception.masks import dilate
from common.lib.perception.words import head_noun

BURST_FRAMES = 3
"""Frames per burst: 0.1 s at 30 Hz; a miss of probability p survives all of them as p³."""

UNSETTLED_FRAMES = 3
"""Frames a burst takes more when its frames disagree on how many objects of a kind they
list: a detector that missed or merged an object in one frame may have done so in all."""

MIN_RETURNS = 2
"""Frames (of a burst of at least this many) that must return a depth for a pixel to count."""

MASK_SLACK_PX = 4
"""How far a detector's mask edge of one object moves between frames (pixels): erosion or
dilation by a few pixels, so an object's masks in two frames lie within this of each other."""


SAME_OBJECT_OVERLAP = 0.5
"""Two frames' masks are of one object when at least this fraction of the smaller lies in
the larger (a neighbour's mask touches only at its edge)."""


MERGED_SHARE = 0.25
"""A frame's mask of an object this much of which lies on other listed objects of its kind is
a merged detection (a neighbour's mask, dilated a few pixels, meets an object's only along
an edge; two letter blocks merged in one frame lay half on the one listed beside it, dilated
in its own frame)."""


def take_burst(capture: Callable[[], Observation]) -> list[Observation]:
    """The frames of one burst from a still camera: :data:`BURST_FRAMES`, and
    :data:`UNSETTLED_FRAMES` more where those disagree on how many objects of a kind they
    list (:func:`settled`)."""
    frames = [capture() for _ in range(BURST_FRAMES)]
    if not settled(frames):
        frames += [capture() for _ in range(UNSETTLED_FRAMES)]
    return frames


def settled(frames: list[Observation]) -> bool:
    """Whether every frame lists as many objects of each kind (head noun) as the others."""
    counts = [Counter(head_noun(label) for label in frame.labels.values()) for frame in frames]
    return all(count == counts[0] for count in counts[1:])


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
            if not free.any() or _listed(mask, head_noun(label), segmentation, labels):
                continue
            new_id = max(labels, default=-1) + 1
            segmentation[free] = new_id
            labels[new_id] = label
    depth_m = _median_depth(frames)
    return base.model_copy(
        update={
            "rgb": _mean_rgb(frames),
            "depth_m": depth_m,
            "segmentation": _voted(segmentation, labels, frames, base, depth_m),
            "labels": labels,
        }
    )


def _voted(
    segmentation: np.ndarray,
    labels: dict[int, str],
    frames: list[Observation],
    base: Observation,
    depth_m: np.ndarray,
) -> np.ndarray:
    """Each listed object's mask as most of the frames that saw it draw it.

    The frames' masks of one object are its listed mask and each other frame's detection of
    it (:func:`_same_object`). The anchor is the one of median area (the larger middle one
    of an even count): a detector erodes or dilates each frame's mask by a few pixels, and
    erosion can leave a thin or partly hidden object a sliver. A pixel within a few pixels
    of the anchor stays when more than half of the masks hold it, ties going to the anchor
    (a mask eroded in one frame and dilated in another settles on the object's outline).
    Objects are painted far to near, so a nearer one covers a farther one where they meet."""
    voted: list[tuple[float, int, np.ndarray]] = []
    for segment_id, label in labels.items():
        mask = segmentation == segment_id
        if not mask.any():
            continue
        noun = head_noun(label)
        kin = [
            segmentation == other
            for other, other_label in labels.items()
            if other != segment_id and head_noun(other_label) == noun
        ]
        masks = [mask]
        for frame in frames:
            if frame is base:  # its masks are the listed ones
                continue
            match = _same_object(mask, noun, frame, kin)
            if match is not None and not np.array_equal(match, mask):
                masks.append(match)
        anchor = sorted(masks, key=lambda m: int(m.sum()))[len(masks) // 2]
        votes = 2 * np.sum(masks, axis=0) + anchor
        kept = (votes > len(masks)) & dilate(anchor, MASK_SLACK_PX)
        depths = depth_m[kept & (depth_m > 0)]
        distance = float(np.median(depths)) if depths.size else float("inf")
        voted.append((distance, segment_id, kept))
    out = np.full(segmentation.shape, -1, dtype=segmentation.dtype)
    for _, segment_id, kept in sorted(voted, key=lambda v: -v[0]):
        out[kept] = segment_id
    return out


def _same_object(
    mask: np.ndarray, noun: str | None, frame: Observation, kin: list[np.ndarray]
) -> np.ndarray | None:
    """``frame``'s mask of the object under ``mask``: its detection of the same kind with the
    largest overlap relative to the smaller of the two masks (an eroded mask lies inside a
    dilated one: 1), if at least :data:`SAME_OBJECT_OVERLAP`, and not a merge with another
    listed object of that kind (:func:`_merged`); else None."""
    inside = frame.segmentation[mask]
    area = int(mask.sum())
    best, best_overlap = None, SAME_OBJECT_OVERLAP
    for segment_id, count in zip(*np.unique(inside[inside >= 0], return_counts=True), strict=True):
        if head_noun(frame.labels.get(int(segment_id), "")) != noun:
            continue
        other = frame.segmentation == segment_id
        if _merged(other, kin):
            continue
        overlap = count / min(area, int(other.sum()))
        if overlap >= best_overlap:
            best, best_overlap = other, overlap
    return best


def _merged(mask: np.ndarray, kin: list[np.ndarray]) -> bool:
    """Whether ``mask`` is a detection merging its object with others listed of its kind
    (``kin``, touching objects the detector merged in that frame): it holds most of one of
    them (:data:`SAME_OBJECT_OVERLAP`), or :data:`MERGED_SHARE` of it lies on them."""
    shared = [int((mask & k).sum()) for k in kin]
    if any(n >= SAME_OBJECT_OVERLAP * k.sum() for n, k in zip(shared, kin, strict=True)):
        return True
    return sum(shared) >= MERGED_SHARE * mask.sum()


def _listed(
    mask: np.ndarray, noun: str | None, segmentation: np.ndarray, labels: dict[int, str]
) -> bool:
    """True if ``mask`` is of an object of kind ``noun`` already listed: it and the listed
    mask share at least :data:`SAME_OBJECT_OVERLAP` of the smaller of the two. Mere nearness
    is not enough: trash pieces of 10 px lie within a few pixels of each other, and a piece
    another frame saw beside a listed one was dropped (realistic sweep seed 30035)."""
    area = int(mask.sum())
    ids, counts = np.unique(segmentation[mask], return_counts=True)
    for segment_id, shared in zip(ids.tolist(), counts.tolist(), strict=True):
        if segment_id < 0 or head_noun(labels[segment_id]) != noun:
            continue
        if shared >= SAME_OBJECT_OVERLAP * min(area, int((segmentation == segment_id).sum())):
            return True
    return False


def _median_depth(frames: list[Observation]) -> np.ndarray:
    stack = np.stack([f.depth_m for f in frames]).astype(np.float64)
    returned = stack > 0
    count = returned.sum(axis=0)
    # The median of each pixel's returns: sorted with the misses (inf) last, the middle one
    # or the mean of the middle two of the first ``count`` (np.nanmedian's values, ~20× faster).
    ordered = np.sort(np.where(returned, stack, np.inf), axis=0)
    last = np.maximum(count, 1)[None] - 1
    low = np.take_along_axis(ordered, last // 2, axis=0)[0]
    high = np.take_along_axis(ordered, (last + 1) // 2, axis=0)[0]
    median = (low + high) / 2.0
    enough = count >= min(MIN_RETURNS, len(frames))
    return np.where(enough, median, 0.0).astype(frames[0].depth_m.dtype)


def _mean_rgb(frames: list[Observation]) -> np.ndarray:
    mean = np.mean(np.stack([f.rgb for f in frames]).astype(np.float32), axis=0)
    return np.clip(np.rint(mean), 0, 255).astype(np.uint8)
