"""Small parts the detector missed on an object's face: a button on an appliance's panel.

A detector lists a small object (a 3 cm button seen from a metre away) only now and then
(``services/sim_robot/TASKS.md``: under 256 pixels it is missed with some probability, and a
burst of frames only makes the miss rarer). The object it sits on is still listed, and
since the detector paints nearer objects over farther ones its mask has a hole where the
part was: a blob of unlabelled pixels enclosed by the host's mask. :func:`find_missed_parts`
lists such a blob as a ``button`` when the RGB-D says it is one, i.e. when the blob is

* enclosed by one listed object's mask and holds no pixel of another listed object;
* on a vertical face of that object (the face around it has horizontal pixel normals: a
  front panel, not a floor or a top);
* small: at most :data:`PART_MAX_M` across, at least :data:`PART_MIN_M`, from its depth;
* mounted on the face: its depth within :data:`PART_BEHIND_M` behind and
  :data:`PART_PROUD_M` in front of the face around it (a hole through the host reads far
  behind, an object standing in front of it reads far in front);
* of its own colour: its median colour differs from the face around it by at least
  :data:`PART_COLOUR_DN` (a hole of the host's own colour is a gap in its mask).

Both the agents and the Vision Module see the part, since both read the observation through
:func:`common.lib.perception.instances.name_instances`, which calls this first. A scene
whose detector lists every object (the ideal condition) has no such holes and is unchanged.
"""

from __future__ import annotations

import logging

import numpy as np

from common.contracts.observation import Observation
from common.lib.perception.masks import dilate
from common.lib.perception.pointcloud import pixel_normals

log = logging.getLogger(__name__)

PART_LABEL = "button"
"""What a small part of its own colour mounted on an object's vertical face is called: the
control on an appliance's front panel."""
PART_MIN_PX = 12
"""Fewer unlabelled pixels than this are speckle between masks, not a part."""
PART_MIN_M = 0.008
PART_MAX_M = 0.08
"""Span (5th–95th percentile of its points, largest axis) of a part: a button or a knob on a
panel, 1–8 cm; larger holes are a missed object of its own (a drawer, a door)."""
PART_BEHIND_M = 0.01
PART_PROUD_M = 0.04
"""A mounted part's median depth lies at most this far behind / in front of the face around
it (it is flush with the face or sticks out of it a few centimetres; depth noise ~4 mm at
1.2 m, halved by the median over a hundred pixels)."""
PART_COLOUR_DN = 30.0
"""Least difference (largest channel, 8-bit) between a part's median colour and its face's."""
RING_PX = (3, 8)
"""The face around a blob: host pixels 3–8 px from it (the nearest pixels mix the part's
colour in: a dilated host mask reaches over the part's edge)."""
VERTICAL_FACE_NZ = 0.5
"""The face around a part is vertical when its median pixel normal has |z| below this."""
ENCLOSED_MAX_PX = 60
"""A hole in a mask wider than this (pixels) is not looked at: a part at most
:data:`PART_MAX_M` across spans under 60 px from 0.7 m (f ≈ 515 px)."""
NOT_HOSTS = frozenset({"table", "robot"})


def _flood(seed: np.ndarray, free: np.ndarray, limit: int) -> np.ndarray | None:
    """The pixels of ``free`` 4-connected to ``seed`` within ``free``, or None when they
    still grow after ``limit`` steps."""
    reached = seed & free
    count = int(reached.sum())
    for _ in range(limit):
        reached = dilate(reached, 1) & free
        grown = int(reached.sum())
        if grown == count:
            return reached
        count = grown
    return None


def _enclosed_blobs(host: np.ndarray, unlabelled: np.ndarray) -> list[np.ndarray]:
    """The blobs of unlabelled pixels ``host`` encloses (full-image masks): 4-connected
    non-host pixels, at most :data:`ENCLOSED_MAX_PX` across, with host pixels all around."""
    rows, cols = np.flatnonzero(host.any(axis=1)), np.flatnonzero(host.any(axis=0))
    if len(rows) == 0:
        return []
    # an enclosed pixel has host pixels on all four sides: it lies in the host's bounding box
    box = (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1))
    inside = host[box]
    boxed = unlabelled[box] & ~inside
    for axis in (0, 1):
        boxed &= np.maximum.accumulate(inside, axis=axis)
        boxed &= np.flip(np.maximum.accumulate(np.flip(inside, axis), axis=axis), axis)
    candidates = np.zeros_like(host)
    candidates[box] = boxed
    height, width = host.shape
    reach = ENCLOSED_MAX_PX + 2
    blobs = []
    while candidates.any():
        row, col = (int(v) for v in np.argwhere(candidates)[0])
        rows = slice(max(row - reach, 0), min(row + reach + 1, height))
        cols = slice(max(col - reach, 0), min(col + reach + 1, width))
        seed = np.zeros((rows.stop - rows.start, cols.stop - cols.start), dtype=bool)
        seed[row - rows.start, col - cols.start] = True
        local = _flood(seed, ~host[rows, cols], ENCLOSED_MAX_PX)
        full = np.zeros_like(host)
        if local is None:
            full[row, col] = True
            candidates &= ~full
            continue
        full[rows, cols] = local
        candidates &= ~full
        edge = local[0].any() or local[-1].any() or local[:, 0].any() or local[:, -1].any()
        if not edge and (unlabelled[full]).all():
            blobs.append(full)
    return blobs


def _span(points: np.ndarray) -> float:
    low, high = np.percentile(points, [5.0, 95.0], axis=0)
    return float(np.max(high - low))


def _window_points(observation: Observation, window: tuple[slice, slice]) -> np.ndarray:
    """Base-frame points of the pixels in ``window`` (NaN where there is no return)."""
    k = observation.intrinsics
    rows, cols = window
    uu, vv = np.meshgrid(
        np.arange(cols.start, cols.stop, dtype=np.float64),
        np.arange(rows.start, rows.stop, dtype=np.float64),
    )
    depth = observation.depth_m[window].astype(np.float64)
    camera = np.stack([(uu - k.cx) / k.fx * depth, (vv - k.cy) / k.fy * depth, depth], axis=-1)
    transform = observation.camera_pose.matrix()
    points = camera @ transform[:3, :3].T + transform[:3, 3]
    points[depth <= 0] = np.nan
    return points


def _not_on_a_face(
    observation: Observation, points: np.ndarray, ring: np.ndarray, host: np.ndarray
) -> str | None:
    """None when the host's ``ring`` around a blob is a measured vertical face."""
    if int(ring.sum()) < PART_MIN_PX:
        return "too little face around it"
    camera = observation.camera_pose.matrix()[:3, 3]
    normals = pixel_normals(points, np.where(host, 1, 0), camera)[ring]
    normals = normals[np.isfinite(normals[:, 0])]
    if len(normals) < PART_MIN_PX:
        return "face around it not measured"
    if abs(float(np.median(normals[:, 2]))) >= VERTICAL_FACE_NZ:
        return "not on a vertical face"
    return None


def _not_a_part(observation: Observation, blob: np.ndarray, host: np.ndarray) -> str | None:
    """None when ``blob`` (full-image mask) is a part on ``host``'s face, else why not."""
    if int(blob.sum()) < PART_MIN_PX:
        return "too few pixels"
    rows, cols = np.nonzero(blob)
    margin = RING_PX[1] + 2
    height, width = blob.shape
    window = (
        slice(max(int(rows.min()) - margin, 0), min(int(rows.max()) + margin + 1, height)),
        slice(max(int(cols.min()) - margin, 0), min(int(cols.max()) + margin + 1, width)),
    )
    blob, host = blob[window], host[window]
    depth = observation.depth_m[window]
    ring = dilate(blob, RING_PX[1]) & ~dilate(blob, RING_PX[0]) & host
    points = _window_points(observation, window)
    own = points[blob]
    own = own[np.isfinite(own[:, 0])]
    face_depth = depth[ring & (depth > 0)]
    rgb = observation.rgb[window].astype(float)
    difference = np.abs(np.median(rgb[blob], axis=0) - np.median(rgb[ring], axis=0))
    why = _not_on_a_face(observation, points, ring, host)
    if why is None and (len(own) < PART_MIN_PX or len(face_depth) < PART_MIN_PX):
        why = "no depth"
    elif why is None and not PART_MIN_M <= _span(own) <= PART_MAX_M:
        why = f"{_span(own) * 100:.1f} cm across"
    elif why is None:
        proud = float(np.median(face_depth)) - float(np.median(depth[blob & (depth > 0)]))
        if not -PART_BEHIND_M <= proud <= PART_PROUD_M:
            why = f"{proud * 100:.1f} cm in front of the face"
        elif float(np.max(difference)) < PART_COLOUR_DN:
            why = "the face's own colour"
    return why


def find_missed_parts(observation: Observation) -> Observation:
    """``observation`` with every part the detector missed on a listed object's vertical
    face listed as :data:`PART_LABEL` (see the module docstring); unchanged when none."""
    segmentation = observation.segmentation
    hosts = [
        (segment_id, segmentation == segment_id)
        for segment_id, label in observation.labels.items()
        if label not in NOT_HOSTS
    ]
    found: list[tuple[str, np.ndarray]] = []
    for segment_id, host in hosts:
        if not host.any():
            continue
        for blob in _enclosed_blobs(host, segmentation < 0):
            why = _not_a_part(observation, blob, host)
            label = observation.labels[segment_id]
            if why is None:
                found.append((label, blob))
            else:
                log.debug("unlabelled blob on the %s is not a part: %s", label, why)
    if not found:
        return observation
    segmentation = segmentation.copy()
    labels = dict(observation.labels)
    for host_label, blob in found:
        new_id = max(labels) + 1
        segmentation[blob] = new_id
        labels[new_id] = PART_LABEL
        log.info(
            "a %s the detector missed on the %s (%d px)", PART_LABEL, host_label, int(blob.sum())
        )
    return observation.model_copy(update={"segmentation": segmentation, "labels": labels})
