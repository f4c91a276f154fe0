"""One name per object: a detector may give several objects one label ("block", "block");
the agents and the Vision Module refer to objects by label, so they must tell them apart the
same way. Both call :func:`name_instances` on the observation they read.

A detection of a repeated label covering about k times the others' median area (in square
metres on the surface, from depth) holds k touching objects the detector merged; it is cut
into k parts across its longest image direction before naming (:data:`MERGED_AREA_RATIO`).

A repeated label's instances are named by what is printed on them when it can be read
(``"block T"``: the letter of :func:`common.lib.perception.glyphs.read_glyph`, kept only
when the read is sure and no other instance reads the same), else numbered left to right
in the image (``"block 2"``). Labels that occur once are kept as they are, so a scene whose
detector already names every object (the ideal condition) is unchanged.
"""

from __future__ import annotations

import itertools
import logging
from collections import defaultdict

import numpy as np

from common.contracts.errors import GroundingError
from common.contracts.observation import Observation
from common.lib.perception.glyphs import read_glyph

log = logging.getLogger(__name__)

MERGED_AREA_RATIO = 1.6
"""A detection this many times the median area of its label's others holds several objects:
two touching ones cover about twice one's area; a single one this much larger than its
kind's median would be a different kind of object."""

MAX_MERGED = 4
"""The most objects one detection is cut into."""


def name_instances(observation: Observation) -> Observation:
    """``observation`` with every label unique (see the module docstring)."""
    by_label: dict[str, list[int]] = defaultdict(list)
    for segment_id, label in observation.labels.items():
        by_label[label].append(segment_id)
    repeated = {label: ids for label, ids in by_label.items() if len(ids) > 1}
    if not repeated:
        return observation
    segmentation = observation.segmentation.copy()
    labels = dict(observation.labels)
    for label, ids in repeated.items():
        for merged, parts in _merged(observation, ids).items():
            pieces = _cut(segmentation == merged, parts)
            for piece in pieces[1:]:
                new_id = max(labels) + 1
                segmentation[piece] = new_id
                labels[new_id] = label
                ids.append(new_id)
            log.info("%s (segment %d): %d merged objects cut apart", label, merged, parts)
    split = observation.model_copy(update={"segmentation": segmentation, "labels": labels})
    for label, ids in repeated.items():
        labels.update(_instance_names(split, label, ids))
    return split.model_copy(update={"labels": labels})


def _surface_area_m2(observation: Observation, mask: np.ndarray) -> float:
    """The area the pixels of ``mask`` with a depth return cover, seen face-on (m²)."""
    depth = observation.depth_m[mask]
    depth = depth[depth > 0].astype(np.float64)
    k = observation.intrinsics
    return float(np.sum(depth**2) / (k.fx * k.fy))


def _merged(observation: Observation, ids: list[int]) -> dict[int, int]:
    """Segment id → how many objects it holds, for the detections of one label that cover
    :data:`MERGED_AREA_RATIO` times or more the median of the others."""
    areas = {i: _surface_area_m2(observation, observation.segmentation == i) for i in ids}
    merged = {}
    for segment_id, area in areas.items():
        others = [a for i, a in areas.items() if i != segment_id and a > 0]
        if not others:
            continue
        ratio = area / float(np.median(others))
        if ratio >= MERGED_AREA_RATIO:
            merged[segment_id] = min(MAX_MERGED, round(ratio))
    return merged


def _cut(mask: np.ndarray, parts: int) -> list[np.ndarray]:
    """``mask`` cut into ``parts`` of equal pixel count across its longest image direction."""
    rows, cols = np.nonzero(mask)
    pixels = np.stack([cols, rows], axis=1).astype(np.float64)
    centred = pixels - pixels.mean(axis=0)
    longest = np.linalg.svd(centred, full_matrices=False)[2][0]
    along = centred @ longest
    edges = np.quantile(along, np.linspace(0.0, 1.0, parts + 1))
    pieces = []
    for lo, hi in itertools.pairwise(edges):
        keep = (along >= lo) & (along <= hi) if hi == edges[-1] else (along >= lo) & (along < hi)
        piece = np.zeros_like(mask)
        piece[rows[keep], cols[keep]] = True
        pieces.append(piece)
    return pieces


def _instance_names(observation: Observation, label: str, ids: list[int]) -> dict[int, str]:
    """Segment id → unique name for the instances ``ids`` of ``label``."""
    masks = {i: observation.segmentation == i for i in ids}
    columns = {i: float(np.nonzero(m)[1].mean()) if m.any() else 0.0 for i, m in masks.items()}
    letters: dict[int, str] = {}
    for segment_id in ids:
        try:
            read = read_glyph(
                observation.rgb,
                observation.depth_m,
                masks[segment_id],
                observation.intrinsics,
                observation.camera_pose,
            )
        except GroundingError as exc:
            log.debug("%s (segment %d): no letter read: %s", label, segment_id, exc)
            continue
        if read.sure:
            letters[segment_id] = read.letter
        else:
            log.info(
                "%s (segment %d): letter unsure (%s at %.2f, lead %.3f): not guessed",
                label,
                segment_id,
                read.letter,
                read.confidence,
                read.margin,
            )
    counts: dict[str, int] = defaultdict(int)
    for letter in letters.values():
        counts[letter] += 1
    names: dict[int, str] = {}
    for number, segment_id in enumerate(sorted(ids, key=columns.__getitem__), start=1):
        letter = letters.get(segment_id)
        unique = letter is not None and counts[letter] == 1
        names[segment_id] = f"{label} {letter}" if unique else f"{label} {number}"
    return names
