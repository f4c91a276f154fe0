"""The camera mount of the ``realistic`` condition: pose and focal length per seed, and the
calibration error of the extrinsics the pipeline is given (it is not told the error).

Frames: positions in the robot base frame (m). MuJoCo cameras look along their −z with +y up;
the reported pose is T_base_camera in the OpenCV optical frame (x right, y down, z forward).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

POSITION_JITTER_M = 0.08
LOOK_AT_JITTER_M = 0.05
ROLL_JITTER_DEG = 3.0
FOCAL_JITTER = 0.03
CALIBRATION_TRANSLATION_M = 0.004
CALIBRATION_ROTATION_DEG = 0.4


def rotation_about(axis: np.ndarray, angle_rad: float) -> np.ndarray:
    """Rotation matrix of ``angle_rad`` about the unit vector ``axis`` (Rodrigues)."""
    x, y, z = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + math.sin(angle_rad) * k + (1.0 - math.cos(angle_rad)) * (k @ k)


def look_at_rotation(position_m: np.ndarray, target_m: np.ndarray, roll_rad: float) -> np.ndarray:
    """MuJoCo camera rotation (columns: image right, image up, −forward) looking from
    ``position_m`` at ``target_m`` with world z up, rolled by ``roll_rad`` about the optical
    axis (positive: the image turns counter-clockwise as seen by the camera)."""
    forward = target_m - position_m
    forward = forward / np.linalg.norm(forward)
    right = np.cross(forward, np.array([0.0, 0.0, 1.0]))
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rotation = np.column_stack([right, up, -forward])
    return rotation @ rotation_about(np.array([0.0, 0.0, 1.0]), roll_rad)


def scaled_fovy_deg(fovy_deg: float, focal_scale: float) -> float:
    """Vertical field of view (deg) of a lens whose focal length is ``focal_scale`` × nominal."""
    half = math.radians(fovy_deg) / 2.0
    return math.degrees(2.0 * math.atan(math.tan(half) / focal_scale))


@dataclass(frozen=True)
class CameraMount:
    """One seed's camera: true pose (base frame), focal scale and calibration error.

    ``error_matrix`` is the 4×4 transform (camera optical frame) by which the reported
    extrinsics differ from the truth: T_reported = T_true · error.
    """

    position_m: np.ndarray
    look_at_m: np.ndarray
    roll_rad: float
    focal_scale: float
    error_matrix: np.ndarray

    def rotation(self) -> np.ndarray:
        """The MuJoCo camera rotation (base frame)."""
        return look_at_rotation(self.position_m, self.look_at_m, self.roll_rad)

    def reported(self, t_base_camera: np.ndarray) -> np.ndarray:
        """The extrinsics the pipeline is given for the true ``t_base_camera`` (4×4)."""
        return t_base_camera @ self.error_matrix

    @property
    def calibration_error(self) -> tuple[float, float]:
        """(translation error m, rotation error deg) of the reported extrinsics."""
        angle = math.acos(np.clip((np.trace(self.error_matrix[:3, :3]) - 1.0) / 2.0, -1, 1))
        return float(np.linalg.norm(self.error_matrix[:3, 3])), math.degrees(angle)


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def sample_mount(
    rng: np.random.Generator, nominal_position_m: np.ndarray, nominal_look_at_m: np.ndarray
) -> CameraMount:
    """Draw a mount around the nominal pose: position ±8 cm and look-at ±5 cm per axis, roll
    ±3°, focal length ±3%; a calibration error of at most 4 mm and 0.4°."""
    position = nominal_position_m + rng.uniform(-POSITION_JITTER_M, POSITION_JITTER_M, 3)
    look_at = nominal_look_at_m + rng.uniform(-LOOK_AT_JITTER_M, LOOK_AT_JITTER_M, 3)
    roll = math.radians(float(rng.uniform(-ROLL_JITTER_DEG, ROLL_JITTER_DEG)))
    focal = 1.0 + float(rng.uniform(-FOCAL_JITTER, FOCAL_JITTER))
    error = np.eye(4)
    angle = math.radians(float(rng.uniform(0.0, CALIBRATION_ROTATION_DEG)))
    error[:3, :3] = rotation_about(_unit(rng), angle)
    error[:3, 3] = _unit(rng) * float(rng.uniform(0.0, CALIBRATION_TRANSLATION_M))
    return CameraMount(position, look_at, roll, focal, error)
