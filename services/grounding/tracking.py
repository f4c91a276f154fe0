"""Which object of a re-observation is which object of the last one, and whether it is hidden.

A detector names objects per frame: "trash 2" is numbered by where it lies now, "pink
trash" loses its colour once the other trash of its kind is out of sight, a scribble under
the eraser is not listed at all. Re-grounding while a program runs must keep each object's
identity through that, and must not take a view of an object that the arm or the tool in
hand hides for where the object is.

:func:`track_objects` compares the view a grounding was made from (``before``) with the new
one (``after``), from the same camera:

* **identity** — each object of ``before`` is matched to the label in ``after`` of its kind
  (same head noun: "trash 2" and "pink trash" are both trash) and of its colour (the
  detector's colour words where both labels carry one, else the chromaticity of its pixels
  within :data:`HUE_TOLERANCE`: the scribble that lost its adjective "red" is not the blue
  one) whose points lie nearest its own, within
  :data:`TRACK_GATE_M`; nearest pairs first, each label taken once;
* **visibility** — over the object's pixels in ``before``, the share where ``after`` sees
  another object (the arm, the tool in hand, a neighbour) nearer the camera
  (:data:`DEPTH_MARGIN_M`) is what now hides it; the share where it sees farther, or the
  table, is where it left. An object hidden (≥ :data:`HIDDEN_SHARE`) that has not left
  (< :data:`LEFT_SHARE`) keeps its values: where it is seen now is not where it is;
* **lost** — an object with nothing of its kind in view, its place empty
  (:data:`LOST_SHARE`) and nowhere near it to hide has left the cell (a re-grounding cannot
  go on); one merely not found keeps its values. Somewhere to hide is anything (the arm, the
  tool in hand, a container's wall) standing in front of the surface the object stood on,
  within :data:`TRACK_GATE_M` of its place, over at least as many pixels as the object
  showed (:func:`room_to_hide`): a piece swept into the dustpan under the brush is not gone;
* **support** — an object hidden where it was that lies on another (most of the pixels
  around it are that object's, :func:`support_of`) moves with it: a scribble under the eraser
  goes where its whiteboard's registered motion takes it;
* **motion** — how the object moved: its points registered from the earlier view onto the
  new one (:func:`~common.lib.perception.registration.rigid_motion`, from the shift of their
  median); a re-grounded value farther than :data:`AGREE_M` (:data:`AGREE_DEG`) from where
  that motion puts the old one was measured on a view the motion does not explain — a part
  hidden, another object's points joined — and the motion's value stands instead. Without a
  registration, the shift of the median is the displacement its keypoints should share, and
  a keypoint whose object's points stayed (:data:`SHIFT_SHARE`) keeps its value.
"""

from __future__ import annotations

from collections.abc import Collection, Hashable, Mapping
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from common.contracts.errors import GroundingError
from common.lib.perception.masks import dilate
from common.lib.perception.pointcloud import SceneCloud
from common.lib.perception.registration import Motion, rigid_motion
from common.lib.perception.words import colours_of, head_noun

K = TypeVar("K", bound=Hashable)

TRACK_GATE_M = 0.25
"""Farthest an object's points may have gone between two views and still be the object (m):
a sweep stroke pushes a piece about this far."""
DEPTH_MARGIN_M = 0.02
"""A pixel's depth changed when it differs by more than this (m): several σ of the noise."""
HIDDEN_SHARE = 0.1
LEFT_SHARE = 0.2
"""Shares of an object's former pixels: seen nearer (something in front of it), seen farther
(it is no longer there)."""
HUE_TOLERANCE = 0.2
"""Largest distance of two objects' mean chromaticities (r, g of r+g+b = 1) for one to be the
other: exposure and shade change brightness, not this; the white balance of another frame and
the arm's shadow move it by up to about 0.1 (a ball under the gripper), red and blue lie 0.8
apart."""
LOST_SHARE = 0.8
"""Share of an object's former pixels that must show what was behind it (or the table) for
the object to count as gone."""
SUPPORT_LABEL = "table"
AGREE_M = 0.02
"""How far a re-grounded keypoint may lie from where its object's motion puts it (m)."""
AGREE_DEG = 10.0
"""The same for an axis fixed in the object (degrees)."""
SHIFT_AGREE_M = 0.05
"""Without a registration: how far a keypoint's displacement may differ from the shift of
its object's median (m), which a partly hidden object's moves by a few centimetres."""
SHIFT_SHARE = 0.5
"""Without a registration, a keypoint moves only with its object: its median must have
shifted by at least this share of the keypoint's displacement (a nut under the hovering
gripper, its median 1 cm off, had its top re-measured 4 cm away on a neighbour's axis)."""


@dataclass(frozen=True)
class Track:
    """One object of the earlier view in the new one: its label there (None: not found) and
    whether it is hidden where it was (then its values are kept)."""

    label: str | None
    hidden: bool
    hidden_share: float
    left_share: float
    lost: bool = False
    shift: np.ndarray | None = None
    """Displacement of the median of its points (m, base frame), when it was matched."""
    motion: Motion | None = None
    """Its registered rigid motion, when the two views share enough of it."""

    def expected_point(self, old: np.ndarray, new: np.ndarray) -> np.ndarray | None:
        """Where the object's motion puts a keypoint that was at ``old``, if ``new`` (as
        re-grounded) disagrees with it; None when ``new`` is the object's own."""
        if self.motion is not None:
            expected = self.motion.point(old)
            return expected if np.linalg.norm(new - expected) > AGREE_M else None
        if self.shift is None:
            return None
        moved = new - old
        if np.linalg.norm(moved - self.shift) > SHIFT_AGREE_M:
            return old
        if np.linalg.norm(self.shift) < SHIFT_SHARE * np.linalg.norm(moved):
            return old  # its points stayed: the value moved with what hides part of it
        return None

    def expected_axis(self, old: np.ndarray, new: np.ndarray) -> np.ndarray | None:
        """The same for a direction fixed in the object."""
        if self.motion is None:
            return None
        expected = self.motion.direction(old)
        cosine = float(np.clip(np.dot(expected, new), -1.0, 1.0))
        return expected if np.degrees(np.arccos(cosine)) > AGREE_DEG else None

    def note(self) -> str:
        """Why its values were kept, for the evidence."""
        return (
            f"hidden in the re-observation ({self.hidden_share:.0%} of it behind something "
            f"nearer the camera, {self.left_share:.0%} left): kept"
        )


def object_kind(label: str) -> str:
    """The kind of object a label names (its head noun: "grey trash 2" → "trash")."""
    return head_noun(label) or label


def _centre(scene: SceneCloud, label: str) -> np.ndarray | None:
    try:
        points = scene.object(label).points
    except GroundingError:
        return None
    return np.median(points, axis=0) if len(points) else None


def _chromaticity(scene: SceneCloud, label: str) -> np.ndarray | None:
    """Mean (r, g) of the label's pixels, brightness divided out."""
    mask = np.isin(scene.observation.segmentation, scene.segment_ids(label))
    if not mask.any():
        return None
    rgb = scene.observation.rgb[mask].astype(float).mean(axis=0)
    total = float(rgb.sum())
    return rgb[:2] / total if total > 0 else None


def _same_colour(before: SceneCloud, label: str, after: SceneCloud, other: str) -> bool:
    """Whether ``other`` of ``after`` may be ``label`` of ``before`` by colour: the
    detector's colour words when both labels have them (it names colours only to tell
    objects of one kind apart, and grey and blue lie closer in chromaticity than the
    tolerance), else the pixels' chromaticity."""
    words, other_words = colours_of(label), colours_of(other)
    if words and other_words:
        return bool(words & other_words)
    first, second = _chromaticity(before, label), _chromaticity(after, other)
    if first is None or second is None:
        return True
    return bool(np.linalg.norm(first - second) <= HUE_TOLERANCE)


def _shares(
    before: SceneCloud, after: SceneCloud, label: str, same: str | None
) -> tuple[float, float]:
    """(hidden, left) shares of ``label``'s pixels in ``before``; ``same``: its label in
    ``after``, whose own pixels hide nothing of it (see the module)."""
    mask = np.isin(before.observation.segmentation, before.segment_ids(label))
    old, new = before.observation.depth_m[mask], after.observation.depth_m[mask]
    valid = np.isfinite(old) & np.isfinite(new) & (old > 0) & (new > 0)
    if not valid.any():
        return 0.0, 0.0
    change = new[valid] - old[valid]
    seen_now = after.observation.segmentation[mask][valid]
    itself = np.isin(seen_now, after.segment_ids(same or ""))
    hidden = (change < -DEPTH_MARGIN_M) & ~itself
    # left: something farther shows there now, or the table itself (a low object's floor
    # lies within the depth margin of the table it stood on)
    left = (change > DEPTH_MARGIN_M) | np.isin(seen_now, after.segment_ids(SUPPORT_LABEL))
    return float(np.mean(hidden)), float(np.mean(left))


SUPPORT_RING_PX = 4
"""Width of the ring of pixels around an object whose labels say what it lies on (px)."""
SUPPORT_MAJORITY = 0.5
"""Share of that ring one label must hold to be the object's support."""
NEVER_SUPPORT = frozenset({SUPPORT_LABEL, "robot"})
"""The table does not move; the arm holds, it does not carry what lies on it."""


def support_of(scene: SceneCloud, label: str, held: Collection[str] = ()) -> str | None:
    """What ``label`` lies on or is drawn on, as its surroundings in the image show: the
    label of most (:data:`SUPPORT_MAJORITY`) of a ring of pixels around it — not the table,
    the arm, an object ``held`` by it or one of its own kind; None when no such label holds
    most of the ring."""
    segmentation = scene.observation.segmentation
    mask = np.isin(segmentation, scene.segment_ids(label))
    if not mask.any():
        return None
    ring = segmentation[dilate(mask, SUPPORT_RING_PX) & ~mask]
    ids, counts = np.unique(ring[ring >= 0], return_counts=True)
    if not len(ids):
        return None
    best = int(np.argmax(counts))
    name = scene.labels.get(int(ids[best]))
    if (
        name is None
        or name in NEVER_SUPPORT
        or name in held
        or object_kind(name) == object_kind(label)
    ):
        return None
    return name if counts[best] >= SUPPORT_MAJORITY * len(ring) else None


def support_motion(
    before: SceneCloud, label: str, after: SceneCloud, held: Collection[str] = ()
) -> Motion | None:
    """The registered motion between the two views of what ``label`` lies on
    (:func:`support_of`), None when it has none or its motion is not seen: a scribble hidden
    under the eraser moved with the whiteboard it is drawn on."""
    support = support_of(before, label, held)
    if support is None:
        return None
    track = track_objects({support: (before, support)}, after)[support]
    return track.motion if track.label is not None and not track.hidden else None


def room_to_hide(before: SceneCloud, label: str, after: SceneCloud) -> bool:
    """Whether ``after`` could hide ``label`` of ``before`` within :data:`TRACK_GATE_M` of
    where it was: over as many pixels as it showed, the ray to what ``after`` sees (not the
    support, not one of its kind) passes higher than the object stands before it meets the
    height of the object's base there."""
    try:
        cloud = before.object(label)
    except GroundingError:
        return False
    if not len(cloud.points):
        return False
    base_z = float(np.percentile(cloud.points[:, 2], 5))
    height = float(np.percentile(cloud.points[:, 2], 95)) - base_z
    centre = np.median(cloud.points[:, :2], axis=0)
    seen, camera = after.points, after.camera
    above = np.isfinite(seen[..., 2]) & (seen[..., 2] > base_z + max(height, DEPTH_MARGIN_M))
    others = ~np.isin(
        after.observation.segmentation,
        [
            sid
            for sid, name in after.labels.items()
            if name == SUPPORT_LABEL or object_kind(name) == object_kind(label)
        ],
    )
    candidates = above & others & (seen[..., 2] < camera[2])
    rays = seen[candidates] - camera
    # where each ray comes down to the object's base height, behind what it sees
    reach = (base_z - camera[2]) / rays[:, 2]
    behind = camera[:2] + reach[:, None] * rays[:, :2]
    near = np.linalg.norm(behind - centre, axis=1) <= TRACK_GATE_M
    shown = int(np.isin(before.observation.segmentation, before.segment_ids(label)).sum())
    return int(near.sum()) >= shown


def track_objects(objects: Mapping[K, tuple[SceneCloud, str]], after: SceneCloud) -> dict[K, Track]:
    """Each object — keyed by the caller, seen in its own earlier view under a label — in
    ``after`` (see the module docstring); one assignment over all of them, so that two
    objects last seen in different views never take the same label."""
    centres = {key: _centre(before, label) for key, (before, label) in objects.items()}
    kinds = {object_kind(label) for _before, label in objects.values()}
    candidates = {
        label: _centre(after, label)
        for label in set(after.labels.values())
        if object_kind(label) in kinds
    }
    pairs = []
    for key, (before, label) in objects.items():
        centre = centres[key]
        for other, seen in candidates.items():
            if centre is None or seen is None or object_kind(other) != object_kind(label):
                continue
            distance = float(np.linalg.norm(seen - centre))
            if distance <= TRACK_GATE_M and _same_colour(before, label, after, other):
                pairs.append((distance, key, other))
    matched: dict[K, str] = {}
    for _distance, key, other in sorted(pairs, key=lambda pair: pair[0]):
        if key not in matched and other not in matched.values():
            matched[key] = other
    tracks = {}
    for key, (before, label) in objects.items():
        other = matched.get(key)
        hidden, left = _shares(before, after, label, other)
        centre, seen = centres[key], candidates.get(other) if other else None
        motion = None
        if other is not None and centre is not None and seen is not None:
            motion = rigid_motion(
                before.object(label).points, after.object(other).points, seen - centre
            )
        tracks[key] = Track(
            label=other,
            hidden=hidden >= HIDDEN_SHARE and left < LEFT_SHARE,
            hidden_share=hidden,
            left_share=left,
            lost=other is None
            and left >= LOST_SHARE
            and not any(
                object_kind(c) == object_kind(label)
                for c, at in candidates.items()
                if at is not None
            )
            and not room_to_hide(before, label, after),
            shift=seen - centre if seen is not None and centre is not None else None,
            motion=motion,
        )
    return tracks
