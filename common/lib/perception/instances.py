"""One name per object: a detector may give several objects one label ("block", "block");
the agents and the Vision Module refer to objects by label, so they must tell them apart the
same way. Both call :func:`name_instances` on the observation they read.

A repeated label's instances are named by what is printed on them when it can be read
(``"block T"``: the letter of :func:`common.lib.perception.glyphs.read_glyph`, kept only
when the read is sure and no other instance reads the same), else numbered left to right
in the image (``"block 2"``). Labels that occur once are kept as they are, so a scene whose
detector already names every object (the ideal condition) is unchanged.
"""

from __future__ import annotations

import logging
from collections import defaultdict

import numpy as np

from common.contracts.errors import GroundingError
from common.contracts.observation import Observation
from common.lib.perception.glyphs import read_glyph

log = logging.getLogger(__name__)


def name_instances(observation: Observation) -> Observation:
    """``observation`` with every label unique (see the module docstring)."""
    by_label: dict[str, list[int]] = defaultdict(list)
    for segment_id, label in observation.labels.items():
        by_label[label].append(segment_id)
    repeated = {label: ids for label, ids in by_label.items() if len(ids) > 1}
    if not repeated:
        return observation
    labels = dict(observation.labels)
    for label, ids in repeated.items():
        labels.update(_instance_names(observation, label, ids))
    return observation.model_copy(update={"labels": labels})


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
