"""The ``realistic`` condition's observation: the rendered arrays through the sensor models.

Reads the compiled model only to describe the renderer's segments to the detector (category
word, colour, expected unoccluded area) and to mark shiny surfaces for the depth camera; the
models themselves (``sensors/``) are pure numpy.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from common.contracts.base import Pose
from common.contracts.observation import CameraIntrinsics
from services.sim_robot.sensors.detector import Candidate
from services.sim_robot.sensors.rig import SPECULAR_CATEGORIES, SensingRig, category_of

STUFF = ("table", "robot")
EXPECTED_AREA_FILL = 0.35  # an object's silhouette ≈ a third of its bounding sphere's disc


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
    cam = data.cam_xpos[camera_id]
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
        radius = float(model.geom_rbound[geoms].max())
        distance = float(np.linalg.norm(data.geom_xpos[geoms].mean(axis=0) - cam))
        expected = EXPECTED_AREA_FILL * math.pi * (focal_px * radius / max(distance, 0.1)) ** 2
        colour = tuple(float(c) for c in np.mean(colours, axis=0)[:3])
        out.append(Candidate(seg_id, category_of(label), colour, expected))
    return out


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
