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
from common.contracts.errors import ConfigError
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


def render_context_key(model: mujoco.MjModel) -> tuple | None:
    """Everything MuJoCo's render context (``mjr_makeContext``) takes from a model without
    meshes, textures, materials, height fields, skins or flexes: two such models with equal
    keys are rendered alike by one context. None for a model with any of them (its context is
    made anew)."""
    if model.nmesh or model.ntex or model.nmat or model.nhfield or model.nskin or model.nflex:
        return None
    vis = model.vis
    planes = model.geom_size[model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE]
    return (
        float(model.stat.extent),
        float(vis.map.shadowclip),
        float(vis.map.shadowscale),
        float(vis.map.fogstart),
        float(vis.map.fogend),
        tuple(float(c) for c in vis.rgba.fog),
        int(vis.global_.offwidth),
        int(vis.global_.offheight),
        float(vis.global_.linewidth),
        int(vis.quality.offsamples),
        int(vis.quality.shadowsize),
        int(vis.quality.numslices),
        int(vis.quality.numstacks),
        int(vis.quality.numquads),
        planes.tobytes(),
    )


class Offscreen:
    """An offscreen GL context (``MUJOCO_GL``) with MuJoCo's render context for one model at
    a time; close it (or use ``with``) when done.

    The GL context lives as long as this object: a fresh one costs ~100 ms with its first
    frames on a software rasteriser (~300 ms for a process's first), while :meth:`load` makes
    the next model's render context (a reset and its observation take 4–7 ms longer that way)
    unless the loaded one is the context the next model would make
    (:func:`render_context_key`). Use it from one thread at a time (the context is made current
    on the calling thread for every render).
    """

    def __init__(self, width: int, height: int, max_geom: int = 10000) -> None:
        self.width, self.height = width, height
        self.max_geom = max_geom
        self._gl = mujoco.GLContext(width, height)
        self._gl.make_current()
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._context: mujoco.MjrContext | None = None
        self._context_key: tuple | None = None
        self._scene: mujoco.MjvScene | None = None
        self.model: mujoco.MjModel | None = None

    def __enter__(self) -> Offscreen:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def load(self, model: mujoco.MjModel) -> None:
        """Render ``model`` from now on (its meshes and textures uploaded; the last freed)."""
        buffer = model.vis.global_
        if self.width > buffer.offwidth or self.height > buffer.offheight:
            raise ConfigError(
                f"a {self.width}×{self.height} camera image exceeds the model's offscreen "
                f"buffer of {buffer.offwidth}×{buffer.offheight}",
                hint="lower robot.render_width/render_height or raise <visual><global "
                "offwidth/offheight> in the world",
            )
        self._gl.make_current()
        self._scene = mujoco.MjvScene(model=model, maxgeom=self.max_geom)
        key = render_context_key(model)
        if self._context is None or key is None or key != self._context_key:
            self._free_context()
            self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._context)
            self._context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
            self._context_key = key
        self.model = model

    def render(
        self, data: mujoco.MjData, camera_id: int, option: mujoco.MjvOption
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """RGB uint8 (H, W, 3), depth float32 (H, W, metres along the optical axis) and the
        (object id, object type) int32 (H, W, 2) of each pixel (−1 for background), row 0 at
        the top, of the loaded model: two passes, the colour one and a segment pass whose
        depth buffer is read too (MuJoCo's renderer reads depth from a segment pass: more
        exact far away)."""
        assert self._context is not None and self._scene is not None and self.model is not None
        self._gl.make_current()
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        camera.fixedcamid = camera_id
        scene, context = self._scene, self._context
        mujoco.mjv_updateScene(
            self.model, data, option, None, camera, mujoco.mjtCatBit.mjCAT_ALL.value, scene
        )
        rgb = np.empty((self.height, self.width, 3), dtype=np.uint8)
        mujoco.mjr_render(self._rect, scene, context)
        mujoco.mjr_readPixels(rgb, None, self._rect, context)
        flags = scene.flags.copy()
        try:
            scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
            scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
            ids = np.empty((self.height, self.width, 3), dtype=np.uint8)
            depth = np.empty((self.height, self.width), dtype=np.float32)
            mujoco.mjr_render(self._rect, scene, context)
            mujoco.mjr_readPixels(ids, depth, self._rect, context)
        finally:
            np.copyto(scene.flags, flags)
        return (
            np.flipud(rgb).copy(),
            np.flipud(self._metric_depth(depth)).copy(),
            np.flipud(self._objects(ids)).copy(),
        )

    def _metric_depth(self, buffer: np.ndarray) -> np.ndarray:
        # The depth buffer in reversed-Z (MuJoCo's mjDEPTH_ZEROFAR) → metres along the axis,
        # in the float32/float64 steps of MuJoCo's own Renderer, so the values match it bit
        # for bit.
        assert self.model is not None
        extent = self.model.stat.extent
        zfar = np.float32(self.model.vis.map.zfar * extent)
        znear = np.float32(self.model.vis.map.znear * extent)
        c_coef = -(zfar + znear) / (zfar - znear)
        d_coef = -(np.float32(2) * zfar * znear) / (zfar - znear)
        c_coef = np.float32(-0.5) * c_coef - np.float32(0.5)
        d_coef = np.float32(-0.5) * d_coef
        return (d_coef / (buffer.astype(np.float64) + c_coef)).astype(np.float32)

    def _objects(self, ids: np.ndarray) -> np.ndarray:
        # The segment pass colours each pixel with its scene geom's segid + 1 (0: nothing).
        assert self._scene is not None
        segment = (
            ids[..., 0].astype(np.uint32)
            + ids[..., 1].astype(np.uint32) * (1 << 8)
            + ids[..., 2].astype(np.uint32) * (1 << 16)
        )
        scene = self._scene
        lookup = np.full((scene.ngeom + 1, 2), -1, dtype=np.int32)
        visible = [g for g in scene.geoms[: scene.ngeom] if g.segid != -1]
        if visible:
            at = np.array([g.segid + 1 for g in visible], np.int32)
            lookup[at, 0] = [g.objid for g in visible]
            lookup[at, 1] = [g.objtype for g in visible]
        return lookup[segment]

    def _free_context(self) -> None:
        if self._context is not None:
            self._context.free()
            self._context = None
            self._context_key = None

    def close(self) -> None:
        """Free the render context and the GL context."""
        if self._gl is None:
            return
        self._gl.make_current()
        self._free_context()
        self._gl.free()
        self._gl = None


class Camera:
    """One fixed camera of a compiled model, rendered by an :class:`Offscreen` that has
    loaded that model."""

    def __init__(self, offscreen: Offscreen, model: mujoco.MjModel, camera_name: str):
        if offscreen.model is not model:
            offscreen.load(model)
        self.offscreen = offscreen
        self.model = model
        self.camera_id = model.camera(camera_name).id
        self.width, self.height = offscreen.width, offscreen.height
        self._option = mujoco.MjvOption()
        self._option.sitegroup[:] = 0
        self._option.geomgroup[:] = 0
        for group in VISIBLE_GEOM_GROUPS:
            self._option.geomgroup[group] = 1

    def render(
        self, data: mujoco.MjData, geom_segment: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """RGB uint8 (H, W, 3), depth float32 metres (H, W), segment ids int32 (H, W).

        ``geom_segment`` maps geom id → segment id (−1 for unlabelled geoms).
        """
        rgb, depth, objects = self.offscreen.render(data, self.camera_id, self._option)
        zfar = self.model.vis.map.zfar * self.model.stat.extent
        depth[depth >= NO_RETURN_FRACTION * zfar] = 0.0
        ids, types = objects[..., 0], objects[..., 1]
        is_geom = (types == int(mujoco.mjtObj.mjOBJ_GEOM)) & (ids >= 0)
        segmentation = np.full(ids.shape, -1, dtype=np.int32)
        segmentation[is_geom] = geom_segment[ids[is_geom]]
        return rgb, depth, segmentation
