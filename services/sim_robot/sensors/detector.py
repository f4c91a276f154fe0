"""An open-vocabulary detector fed by the renderer's segments (the ``realistic`` condition).

Input: the renderer's segment ids (int32 H×W, one id per object, −1 background) and one
:class:`Candidate` per object (its category word, colour, expected unoccluded pixel count).
Output: the detector's segment ids and labels, as ``Observation.segmentation``/``labels``:

* only objects with at least ``min_pixels`` visible pixels are listed;
* a small object (< ``small_pixels``) or a mostly occluded one (visible < ``occluded_below``
  of its expected area) is missed with probability ``miss_rate`` (drawn per seed);
* labels are category words (``ball``, ``cube``, ``nut``, …), with a colour adjective only
  where two listed objects of one category differ in colour; never a letter, role or task
  word; two detections may share a label;
* each mask is eroded or dilated by 1–3 px (4-neighbour steps); where a dilated mask spills
  onto another detection's own pixels, those stay the other's (as a detector's overlapping
  instance masks would leave a mark on a board its own), elsewhere nearer objects are painted
  last;
* touching objects of one category merge into one detection with probability ``merge_rate``;
* detection ids after the stuff segments (``table`` 0, ``robot`` 1) come in a random order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

COLOUR_NAMES: dict[str, tuple[float, float, float]] = {
    "red": (0.85, 0.1, 0.1),
    "orange": (1.0, 0.5, 0.05),
    "yellow": (0.95, 0.85, 0.1),
    "green": (0.1, 0.7, 0.2),
    "blue": (0.1, 0.3, 0.85),
    "purple": (0.5, 0.2, 0.7),
    "pink": (1.0, 0.5, 0.75),
    "brown": (0.55, 0.35, 0.2),
    "white": (0.95, 0.95, 0.95),
    "grey": (0.5, 0.5, 0.52),
    "black": (0.08, 0.08, 0.08),
}


def colour_name(rgb: tuple[float, float, float] | np.ndarray) -> str:
    """The nearest name in :data:`COLOUR_NAMES` of a linear RGB colour (0..1)."""
    names = list(COLOUR_NAMES)
    table = np.array([COLOUR_NAMES[n] for n in names])
    return names[int(np.argmin(np.linalg.norm(table - np.asarray(rgb)[:3], axis=1)))]


@dataclass(frozen=True)
class Candidate:
    """One object the renderer drew: its segment id, category word, colour (RGB 0..1) and
    the pixel count it would cover unoccluded (0: unknown)."""

    segment_id: int
    category: str
    colour: tuple[float, float, float]
    expected_px: float = 0.0


@dataclass(frozen=True)
class DetectorModel:
    """Detector parameters; ``miss_rate`` and ``merge_rate`` are drawn per seed.

    ``min_pixels`` is an 8×8 px patch, the finest stride of a one-stage detector's feature
    pyramid (nothing smaller gets an anchor); ``small_pixels`` (16×16 px) is where COCO's
    "small" objects end and recall drops.
    """

    min_pixels: int = 64
    small_pixels: int = 256
    occluded_below: float = 0.4
    miss_rate: float = 0.3
    merge_rate: float = 0.5
    max_morph_px: int = 3

    def detect(
        self,
        segmentation: np.ndarray,
        candidates: list[Candidate],
        stuff: dict[int, str],
        rng: np.random.Generator,
        depth_m: np.ndarray | None = None,
    ) -> tuple[np.ndarray, dict[int, str]]:
        """Detector segment ids (int32 H×W, −1 none) and id → label.

        ``stuff`` (renderer id → label: table, robot) is passed through unchanged as ids
        0, 1, …; ``depth_m`` orders overlapping masks (nearer wins).
        """
        masks, seen = [], []
        for cand in candidates:
            mask = segmentation == cand.segment_id
            count = int(mask.sum())
            if count < self.min_pixels or self._missed(cand, count, rng):
                continue
            masks.append(mask)
            seen.append(cand)
        groups = self._merge(masks, seen, rng)
        labels = _labels([[seen[i] for i in group] for group in groups])
        out = np.full(segmentation.shape, -1, dtype=np.int32)
        out_labels: dict[int, str] = {}
        for new_id, (old_id, label) in enumerate(stuff.items()):
            out[segmentation == old_id] = new_id
            out_labels[new_id] = label
        order = rng.permutation(len(groups))
        detections = []
        for rank, g in enumerate(order):
            mask = np.logical_or.reduce([masks[i] for i in groups[g]])
            steps = int(rng.integers(1, self.max_morph_px + 1)) * int(rng.choice([-1, 1]))
            distance = float(np.median(depth_m[mask])) if depth_m is not None else -mask.sum()
            detections.append((distance, len(stuff) + rank, morph(mask, steps), mask, labels[g]))
        for _, new_id, mask, _own, label in sorted(detections, key=lambda d: -d[0]):
            out[mask] = new_id
            out_labels[new_id] = label
        for _, new_id, mask, own, _label in detections:
            out[mask & own] = new_id  # a neighbour's spilt rim never covers what this one shows
        present = set(np.unique(out).tolist())  # an eroded or covered mask may be gone
        kept = {i: v for i, v in out_labels.items() if i < len(stuff) or i in present}
        return out, dict(sorted(kept.items()))

    def _missed(self, cand: Candidate, count: int, rng: np.random.Generator) -> bool:
        hidden = cand.expected_px > 0 and count < self.occluded_below * cand.expected_px
        hard = count < self.small_pixels or hidden
        return bool(hard and rng.random() < self.miss_rate)

    def _merge(
        self, masks: list[np.ndarray], seen: list[Candidate], rng: np.random.Generator
    ) -> list[list[int]]:
        """Groups of detections; touching ones of one category may become one."""
        groups = [[i] for i in range(len(seen))]
        for i in range(len(seen)):
            for j in range(i + 1, len(seen)):
                if seen[i].category != seen[j].category:
                    continue
                gi = next(g for g in groups if i in g)
                gj = next(g for g in groups if j in g)
                if gi is gj or not (morph(masks[i], 2) & masks[j]).any():
                    continue
                if rng.random() < self.merge_rate:
                    gi.extend(gj)
                    groups.remove(gj)
        return groups


def _labels(groups: list[list[Candidate]]) -> list[str]:
    """One label per detection: its category, with a colour where its category's colours
    differ among the detections."""
    colours = [colour_name(group[0].colour) for group in groups]
    by_category: dict[str, set[str]] = {}
    for group, colour in zip(groups, colours, strict=True):
        by_category.setdefault(group[0].category, set()).add(colour)
    return [
        f"{colour} {group[0].category}"
        if len(by_category[group[0].category]) > 1
        else group[0].category
        for group, colour in zip(groups, colours, strict=True)
    ]


def morph(mask: np.ndarray, steps: int) -> np.ndarray:
    """``mask`` dilated (``steps`` > 0) or eroded (< 0) by ``|steps|`` 4-neighbour pixels."""
    out = mask.copy()
    for _ in range(abs(steps)):
        padded = np.pad(out, 1, mode="constant", constant_values=steps < 0)
        shifted = (padded[:-2, 1:-1], padded[2:, 1:-1], padded[1:-1, :-2], padded[1:-1, 2:])
        if steps > 0:
            out = out | np.logical_or.reduce(shifted)
        else:
            out = out & np.logical_and.reduce(shifted)
    return out


def sample_detector(rng: np.random.Generator) -> DetectorModel:
    """A detector whose miss rate (0.15–0.4) and merge rate (0.3–0.7) are drawn per seed."""
    return DetectorModel(
        miss_rate=float(rng.uniform(0.15, 0.4)), merge_rate=float(rng.uniform(0.3, 0.7))
    )
