"""What the camera sees at run start: the ``observation`` artifact every later stage shares."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from common.contracts.base import Model, NDArray, Pose
from common.contracts.robot import RobotState


class CameraIntrinsics(Model):
    """Pinhole intrinsics in pixels (OpenCV convention, no distortion)."""

    width: int = Field(gt=0)
    height: int = Field(gt=0)
    fx: float = Field(gt=0)
    fy: float = Field(gt=0)
    cx: float
    cy: float

    def matrix(self) -> np.ndarray:
        """The 3×3 camera matrix K."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


class Observation(Model):
    """One RGB-D + segmentation view, calibrated to the robot base.

    * ``rgb``: uint8 (H, W, 3).
    * ``depth_m``: float32 (H, W), metres along the optical axis; 0 where there is no return.
    * ``segmentation``: int32 (H, W) segment ids; -1 is background/unlabelled.
    * ``labels``: segment id → object name as a detector would give it ("ball", "white bowl").
    * ``camera_pose``: the camera in the robot base frame, OpenCV optical convention
      (x right, y down, z forward), i.e. ``p_base = T_base_camera @ p_camera``.
    * ``robot_state``: the robot at the moment of capture.
    """

    kind: Literal["observation"] = "observation"
    rgb: NDArray
    depth_m: NDArray
    segmentation: NDArray
    labels: dict[int, str]
    intrinsics: CameraIntrinsics
    camera_pose: Pose
    robot_state: RobotState
    camera_name: str = "scene_camera"

    @model_validator(mode="after")
    def _shapes_agree(self) -> Observation:
        h, w = self.intrinsics.height, self.intrinsics.width
        checks = (
            ("rgb", self.rgb, (h, w, 3), np.uint8),
            ("depth_m", self.depth_m, (h, w), np.float32),
            ("segmentation", self.segmentation, (h, w), np.int32),
        )
        for name, array, shape, dtype in checks:
            if array.shape != shape or array.dtype != dtype:
                raise ValueError(
                    f"{name}: expected {np.dtype(dtype).name} array of shape {shape}, "
                    f"got {array.dtype.name} {array.shape}"
                )
        return self

    def summary(self, detail: bool = False) -> str:
        """One line: image size and the segment labels."""
        del detail
        labels = ", ".join(sorted(set(self.labels.values())))
        h, w = self.depth_m.shape
        return f"{w}×{h} RGB-D, segments: {labels}"
