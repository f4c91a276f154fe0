"""One object as the geometric grounder sees it: its points, extents and derived regions.

An :class:`ObjectView` computes each derived quantity once (extents, the tool frame, whether
it is held) and is shared by every keypoint of that object in one grounding.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from common.contracts.observation import Observation
from common.lib.perception.extents import ObjectExtents, object_extents
from common.lib.perception.pointcloud import ObjectCloud, SceneCloud

HELD_DISTANCE_M = 0.04
"""An object with a visible point this close to the TCP is a tool held in the gripper."""


@dataclass(frozen=True)
class ToolFrame:
    """The end-effector frame at capture time (base frame): TCP position and x/y/z axes."""

    origin: np.ndarray  # (3,)
    rotation: np.ndarray  # (3, 3), columns eef x (orthogonal), y (pinch), z (approach)

    def local(self, points: np.ndarray) -> np.ndarray:
        """(N, 3) coordinates of base-frame points in the eef frame."""
        return (np.asarray(points, dtype=float) - self.origin) @ self.rotation

    def to_base(self, local: np.ndarray) -> np.ndarray:
        """A point given in the eef frame, in the base frame."""
        return self.origin + self.rotation @ np.asarray(local, dtype=float)


def tool_frame(observation: Observation) -> ToolFrame:
    """The eef frame from the observation's robot state (forward kinematics of the robot)."""
    matrix = observation.robot_state.tcp_pose.matrix()
    return ToolFrame(origin=matrix[:3, 3].copy(), rotation=matrix[:3, :3].copy())


class ObjectView:
    """Lazily computed geometry of the object labelled ``label`` in ``scene``."""

    def __init__(self, scene: SceneCloud, label: str) -> None:
        self.scene = scene
        self.label = label
        self.cloud: ObjectCloud = scene.object(label)

    @property
    def points(self) -> np.ndarray:
        return self.cloud.points

    @property
    def camera(self) -> np.ndarray:
        return self.cloud.camera

    @cached_property
    def extents(self) -> ObjectExtents:
        return object_extents(self.scene, self.label)

    @cached_property
    def eef(self) -> ToolFrame:
        return tool_frame(self.scene.observation)

    @cached_property
    def held(self) -> bool:
        """True for a tool in the gripper: part of it lies within HELD_DISTANCE_M of the TCP."""
        if self.label == "robot":
            return False
        distance = np.linalg.norm(self.points - self.eef.origin, axis=1)
        return bool(distance.min() <= HELD_DISTANCE_M)

    def toward_camera_xy(self, at: np.ndarray) -> np.ndarray:
        """Unit horizontal direction from ``at`` toward the camera."""
        d = (self.camera - np.asarray(at, dtype=float))[:2]
        return d / np.linalg.norm(d)

    def mid_height(self) -> float:
        """Halfway between the lowest and highest visible points (m)."""
        return 0.5 * (self.extents.bottom_z + self.extents.top_z)
