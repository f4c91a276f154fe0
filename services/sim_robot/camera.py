"""The fixed RGB-D + segmentation camera, rendered offscreen (``MUJOCO_GL=egl`` or osmesa).

Conventions of the :class:`~common.contracts.observation.Observation` it fills:

* ``camera_pose`` = T_base_camera in the OpenCV optical frame (x right, y down, z forward);
  MuJoCo cameras look along their −z with y up, so T_cv = T_mj · diag(1, −1, −1).
* ``depth_m``: metres along the optical axis (MuJoCo's linearised depth); 0 = no return.
* ``segmentation``: one id per labelled object (a multi-geom object is one segment), −1 for
  background; ``labels`` maps id → name as a detector would say it.
* Intrinsics: square pixels from the vertical field of view, principal point at the image
  centre in the pixel-centre convention (cx = W/2 − 0.5).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from common.contracts.base import Pose
from common.contracts.observation import CameraIntrinsics

_MJ_TO_CV = np.diag([1.0, -1.0, -1.0])
NO_RETURN_FRACTION = 0.99  # depth beyond this fraction of zfar is "no return"
VISIBLE_GEOM_GROUPS = (0, 1, 2)  # group 3 holds hidden geoms (wiped scribble cells, …)


def intrinsics_for(
    model: mujoco.MjModel, camera_id: int, width: int, height: int
) -> CameraIntrinsics:
    """Pinhole intrinsics of a MuJoCo camera rendered at ``width`` × ``height`` pixels."""
    fovy = math.radians(float(model.cam_fovy[camera_id]))
    f = (height / 2.0) / math.tan(fovy / 2.0)
    return CameraIntrinsics(
        width=width, height=height, fx=f, fy=f, cx=width / 2.0 - 0.5, cy=height / 2.0 - 0.5
    )


def camera_pose(data: mujoco.MjData, camera_id: int) -> Pose:
    """T_base_camera (OpenCV optical convention) of a MuJoCo camera."""
    matrix = np.eye(4)
    matrix[:3, :3] = data.cam_xmat[camera_id].reshape(3, 3) @ _MJ_TO_CV
    matrix[:3, 3] = data.cam_xpos[camera_id]
    return Pose.from_matrix(matrix)


class Camera:
    """Renders one fixed camera of a compiled model; close it (or use ``with``) when done."""

    def __init__(self, model: mujoco.MjModel, camera_name: str, width: int, height: int):
        self.model = model
        self.camera_id = model.camera(camera_name).id
        self.width, self.height = width, height
        self._renderer = mujoco.Renderer(model, height=height, width=width)
        self._option = mujoco.MjvOption()
        self._option.sitegroup[:] = 0
        self._option.geomgroup[:] = 0
        for group in VISIBLE_GEOM_GROUPS:
            self._option.geomgroup[group] = 1

    def __enter__(self) -> Camera:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Free the GL context."""
        self._renderer.close()

    def render(
        self, data: mujoco.MjData, geom_segment: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """RGB uint8 (H, W, 3), depth float32 metres (H, W), segment ids int32 (H, W).

        ``geom_segment`` maps geom id → segment id (−1 for unlabelled geoms).
        """
        r = self._renderer
        r.update_scene(data, self.camera_id, self._option)
        rgb = r.render().copy()
        r.enable_depth_rendering()
        r.update_scene(data, self.camera_id, self._option)
        depth = r.render().astype(np.float32)
        r.disable_depth_rendering()
        zfar = self.model.vis.map.zfar * self.model.stat.extent
        depth[depth >= NO_RETURN_FRACTION * zfar] = 0.0
        r.enable_segmentation_rendering()
        r.update_scene(data, self.camera_id, self._option)
        raw = r.render()
        r.disable_segmentation_rendering()
        ids, types = raw[..., 0], raw[..., 1]
        is_geom = (types == int(mujoco.mjtObj.mjOBJ_GEOM)) & (ids >= 0)
        segmentation = np.full(ids.shape, -1, dtype=np.int32)
        segmentation[is_geom] = geom_segment[ids[is_geom]]
        return rgb, depth, segmentation
