"""The ``realistic`` condition's observation: the rendered arrays through the sensor models.

Reads the compiled model only to describe the renderer's segments to the detector (category
word, colour, expected unoccluded area) and to mark shiny surfaces for the depth camera; the
models themselves (``sensors/``) are pure numpy.
"""

from __future__ import annotations

import mujoco
import numpy as np

from common.contracts.base import Pose
from common.contracts.observation import CameraIntrinsics
from common.lib.perception.shapes import hull_area
from services.sim_robot.sensors.detector import Candidate
from services.sim_robot.sensors.rig import SPECULAR_CATEGORIES, SensingRig, category_of

STUFF = ("table", "robot")


def candidates(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    *,
    geom_segment: np.ndarray,
    labels: dict[int, str],
    camera_id: int,
    focal_px: float,
) -> list[Candidate]:
    """One detector candidate per labelled renderer segment other than table and robot."""
    out = []
    for seg_id, label in labels.items():
        if label in STUFF:
            continue
        geoms = np.flatnonzero(geom_segment == seg_id)
        if len(geoms) == 0:
            continue
        colours = [
            model.mat_rgba[model.geom_matid[g]] if model.geom_matid[g] >= 0 else model.geom_rgba[g]
            for g in geoms
        ]
        # a convex object's unoccluded silhouette; a little more where the hull bridges a gap
        expected = projected_hull_px(model, data, geoms, camera_id, focal_px)
        colour = tuple(float(c) for c in np.mean(colours, axis=0)[:3])
        out.append(Candidate(seg_id, category_of(label), colour, expected))
    return out


def _directions() -> np.ndarray:
    """(26, 3) unit vectors toward a cube's corners, edge middles and face centres."""
    grid = np.array([[x, y, z] for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1)])
    grid = grid[np.any(grid != 0, axis=1)].astype(float)
    return grid / np.linalg.norm(grid, axis=1, keepdims=True)


_DIRECTIONS = _directions()
_CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
_RING = np.array([[np.cos(a), np.sin(a), 0.0] for a in np.linspace(0, 2 * np.pi, 16, False)])


def geom_outline(model: mujoco.MjModel, g: int) -> np.ndarray:
    """(N, 3) points in geom ``g``'s frame whose convex hull is (about) the geom: a box's
    corners; points on a sphere, an ellipsoid or a capsule's end spheres; a cylinder's end
    rings; the bounding box's corners for anything else (m)."""
    size = model.geom_size[g]
    kind = int(model.geom_type[g])
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return _CORNERS * size
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return _DIRECTIONS * size[0]
    if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return _DIRECTIONS * size
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        ends = [_DIRECTIONS * size[0] + [0.0, 0.0, z] for z in (-size[1], size[1])]
        return np.vstack(ends)
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return np.vstack([_RING * size[0] + [0.0, 0.0, z] for z in (-size[1], size[1])])
    return model.geom_aabb[g, :3] + _CORNERS * model.geom_aabb[g, 3:]


def projected_hull_px(
    model: mujoco.MjModel, data: mujoco.MjData, geoms: np.ndarray, camera_id: int, focal_px: float
) -> float:
    """Image area (px²) of the convex hull of ``geoms``' outlines (:func:`geom_outline`) seen
    by camera ``camera_id``: what an object covers when nothing is in front of it (a long
    flat tie a long strip, not the disc of its bounding sphere)."""
    points = [
        data.geom_xpos[g] + geom_outline(model, g) @ data.geom_xmat[g].reshape(3, 3).T
        for g in geoms
    ]
    # MuJoCo cameras look along their −z axis, x to the right, y up
    camera_rot = data.cam_xmat[camera_id].reshape(3, 3)
    in_camera = (np.vstack(points) - data.cam_xpos[camera_id]) @ camera_rot
    ahead = np.maximum(-in_camera[:, 2], MIN_RANGE_M)
    return hull_area(focal_px * in_camera[:, :2] / ahead[:, None])


MIN_RANGE_M = 0.1
"""Points nearer the image plane than this are projected as if this far (m)."""


def sense(
    rig: SensingRig,
    frame: int,
    *,
    rendered: tuple[np.ndarray, np.ndarray, np.ndarray],
    cands: list[Candidate],
    labels: dict[int, str],
    intrinsics: CameraIntrinsics,
    t_base_camera: Pose,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[int, str], Pose]:
    """RGB, depth, segments, labels and the reported camera pose of the ``frame``-th view.

    ``rendered`` is the renderer's (rgb uint8, depth float32 m, segment ids int32).
    """
    rgb_true, depth_true, seg_true = rendered
    rng = rig.frame_rng(frame)
    specular_ids = [c.segment_id for c in cands if c.category in SPECULAR_CATEGORIES]
    specular = np.isin(seg_true, specular_ids)
    depth = rig.depth.apply(depth_true, rgb_true, intrinsics.fx, rng, specular)
    rgb = rig.rgb.apply(rgb_true, rng)
    stuff = {i: label for i, label in labels.items() if label in STUFF}
    segmentation, out_labels = rig.detector.detect(seg_true, cands, stuff, rng, depth_true)
    pose = Pose.from_matrix(rig.mount.reported(t_base_camera.matrix()))
    return rgb, depth, segmentation, out_labels, pose


class RealisticSensor:
    """The realistic condition's sensor after one reset: its rig and a frame counter (the
    n-th observation draws the n-th frame's noise); detector candidates described once."""

    def __init__(self, rig: SensingRig) -> None:
        self.rig = rig
        self.frame = 0
        self.candidates: list[Candidate] | None = None

    def observe(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        *,
        geom_segment: np.ndarray,
        labels: dict[int, str],
        camera_id: int,
        rendered: tuple[np.ndarray, np.ndarray, np.ndarray],
        intrinsics: CameraIntrinsics,
        pose: Pose,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[int, str], Pose]:
        """The next frame's RGB, depth, segments, labels and reported camera pose."""
        if self.candidates is None:
            self.candidates = candidates(
                model,
                data,
                geom_segment=geom_segment,
                labels=labels,
                camera_id=camera_id,
                focal_px=intrinsics.fx,
            )
        out = sense(
            self.rig,
            self.frame,
            rendered=rendered,
            cands=self.candidates,
            labels=labels,
            intrinsics=intrinsics,
            t_base_camera=pose,
        )
        self.frame += 1
        return out
