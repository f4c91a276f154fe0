"""One name per object: a detector may give several objects one label ("block", "block");
the agents and the Vision Module refer to objects by label, so they must tell them apart the
same way. Both call :func:`name_instances` on the observation they read.

Where a label's objects carry letters, a detection whose footprint seen from above (its
upper half, from depth) is about k times its label's median holds up to k touching objects
the detector merged — unless one letter reads surely on it. It is cut across its longest
image direction into the number of pieces that reads the most letters; where no cut reads
one, it stays whole (:data:`MERGED_AREA_RATIO`, :func:`_best_cut`). Without letters to
confirm a cut, area alone does not cut: a small object's mask, eroded or dilated by a
detector's few pixels, varies in area several times over (trash pieces of 86 and 184 px came
back as 31 and 208 px, and the larger was cut into four), so touching objects without
letters stay one detection.

A repeated label's instances are named by what is printed on them when it can be read
(``"block T"``: the letter of :func:`common.lib.perception.glyphs.read_glyph`, kept only
when the read is sure and no other instance reads the same), else numbered left to right
in the image (``"block 2"``). Labels that occur once are kept as they are, so a scene whose
detector already names every object (the ideal condition) is unchanged.

First, a small part the detector missed on a listed object's face (a button on a panel) is
listed (:func:`common.lib.perception.mounted.find_missed_parts`).
"""

from __future__ import annotations

import itertools
import logging
from collections import defaultdict

import numpy as np

from common.contracts.errors import GroundingError
from common.contracts.observation import Observation
from common.lib.perception.glyphs import GlyphRead, read_glyph
from common.lib.perception.mounted import find_missed_parts
from common.lib.perception.pointcloud import backproject

log = logging.getLogger(__name__)

MERGED_AREA_RATIO = 1.6
"""A detection this many times the median footprint of its label's others holds several objects:
two touching ones cover about twice one's area; a single one this much larger than its
kind's median would be a different kind of object."""

MAX_MERGED = 4
"""The most objects one detection is cut into."""


def name_instances(observation: Observation) -> Observation:
    """``observation`` with every label unique (see the module docstring)."""
    observation = find_missed_parts(observation)
    by_label: dict[str, list[int]] = defaultdict(list)
    for segment_id, label in observation.labels.items():
        by_label[label].append(segment_id)
    repeated = {label: ids for label, ids in by_label.items() if len(ids) > 1}
    if not repeated:
        return observation
    points = backproject(observation)
    segmentation = observation.segmentation.copy()
    labels = dict(observation.labels)
    names: dict[int, str] = {}
    for label, ids in repeated.items():
        reads = {i: _read(observation, segmentation == i, label) for i in ids}
        lettered = any(read is not None for read in reads.values())
        merges = _merged(points, segmentation, ids, reads) if lettered else {}
        for merged, parts in merges.items():
            pieces = _best_cut(observation, segmentation == merged, parts, label)
            reads[merged] = pieces[0][1]
            for piece, read in pieces[1:]:
                new_id = max(labels) + 1
                segmentation[piece] = new_id
                labels[new_id] = label
                ids.append(new_id)
                reads[new_id] = read
            if len(pieces) > 1:
                log.info("%s (segment %d): %d merged objects cut apart", label, merged, len(pieces))
        names.update(_names(label, ids, reads, segmentation))
    labels.update(names)
    return observation.model_copy(update={"segmentation": segmentation, "labels": labels})


def _read(observation: Observation, mask: np.ndarray, label: str) -> GlyphRead | None:
    """The letter on the object under ``mask``, or None where none can be read surely."""
    try:
        read = read_glyph(
            observation.rgb,
            observation.depth_m,
            mask,
            observation.intrinsics,
            observation.camera_pose,
        )
    except GroundingError as exc:
        log.debug("%s: no letter read: %s", label, exc)
        return None
    if not read.sure:
        log.info(
            "%s: letter unsure (%s at %.2f, lead %.3f): not guessed",
            label,
            read.letter,
            read.confidence,
            read.margin,
        )
        return None
    return read


def footprint_m2(points_xy: np.ndarray) -> float:
    """Area seen from above of an object's points (m²): its extents along its principal
    directions, 5th to 95th percentile (a view-independent size, unlike its pixel count)."""
    if len(points_xy) < 3:
        return 0.0
    centred = points_xy - points_xy.mean(axis=0)
    axes = np.linalg.svd(centred, full_matrices=False)[2]
    along = centred @ axes.T
    spans = np.percentile(along, 95, axis=0) - np.percentile(along, 5, axis=0)
    return float(np.prod(spans))


def _merged(
    points: np.ndarray,
    segmentation: np.ndarray,
    ids: list[int],
    reads: dict[int, GlyphRead | None],
) -> dict[int, int]:
    """Segment id → how many objects it holds, for the detections of one label whose
    footprint is :data:`MERGED_AREA_RATIO` times or more the median of the others'. One
    whose letter reads surely is one object, whatever its size."""
    areas = {}
    for segment_id in ids:
        xyz = points[segmentation == segment_id]
        xyz = xyz[np.isfinite(xyz).all(axis=1)]
        if len(xyz):  # the upper half: lower points include the floor seen past the edges
            low, top = np.percentile(xyz[:, 2], [2, 98])
            xyz = xyz[xyz[:, 2] >= (low + top) / 2]
        areas[segment_id] = footprint_m2(xyz[:, :2])
    merged = {}
    for segment_id, area in areas.items():
        others = [a for i, a in areas.items() if i != segment_id and a > 0]
        if not others or reads.get(segment_id) is not None:
            continue
        ratio = area / float(np.median(others))
        if ratio >= MERGED_AREA_RATIO:
            merged[segment_id] = min(MAX_MERGED, round(ratio))
    return merged


def _best_cut(
    observation: Observation, mask: np.ndarray, parts: int, label: str
) -> list[tuple[np.ndarray, GlyphRead | None]]:
    """``mask`` cut into the number of pieces, from 2 to ``parts``, whose pieces read the most
    letters surely (the fewest pieces on a tie: a footprint can be swollen by stray points),
    each piece with its read; whole where no cut reads any."""
    tried: dict[int, list[tuple[np.ndarray, GlyphRead | None]]] = {}
    best_count, best_sure = 1, 0
    for count in range(2, parts + 1):
        tried[count] = [(piece, _read(observation, piece, label)) for piece in _cut(mask, count)]
        sure = sum(read is not None for _, read in tried[count])
        if sure > best_sure:
            best_count, best_sure = count, sure
        if sure == count:
            break
    return tried.get(best_count, [(mask, None)])  # whole: _merged only takes unread ones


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


def _names(
    label: str, ids: list[int], reads: dict[int, GlyphRead | None], segmentation: np.ndarray
) -> dict[int, str]:
    """Segment id → unique name: ``<label> <letter>`` for a sure letter no other instance
    reads, else ``<label> <n>`` numbered left to right in the image."""
    columns = {}
    for segment_id in ids:
        cols = np.nonzero(segmentation == segment_id)[1]
        columns[segment_id] = float(cols.mean()) if cols.size else 0.0
    counts: dict[str, int] = defaultdict(int)
    for read in reads.values():
        if read is not None:
            counts[read.letter] += 1
    names: dict[int, str] = {}
    for number, segment_id in enumerate(sorted(ids, key=columns.__getitem__), start=1):
        read = reads.get(segment_id)
        unique = read is not None and counts[read.letter] == 1
        names[segment_id] = f"{label} {read.letter}" if unique else f"{label} {number}"
    return names
