"""One object as the geometric grounder sees it: its points, extents and derived regions.

An :class:`ObjectView` computes each derived quantity once (extents, the tool frame, whether
it is held) and is shared by every keypoint of that object in one grounding. The rules come
from the perception library: extents from :mod:`common.lib.perception.extents`, the tool in
hand and its frame from :mod:`common.lib.perception.held`.
"""

from __future__ import annotations

import weakref
from functools import cached_property

import numpy as np

from common.lib.perception.extents import ObjectExtents, object_extents
from common.lib.perception.held import ToolFrame, held_label, tool_frame
from common.lib.perception.pointcloud import ObjectCloud, SceneCloud


class ObjectView:
    """Lazily computed geometry of the object labelled ``label`` in ``scene``.

    A view refers to its scene weakly: the scene's memo keeps what is computed from a view
    (a container's geometry), and a strong reference back would make a cycle that keeps the
    scene's point cloud (megabytes) alive until Python's cyclic collector happens to run.
    """

    def __init__(self, scene: SceneCloud, label: str) -> None:
        self._scene = weakref.ref(scene)
        self.label = label
        self.cloud: ObjectCloud = scene.object(label)

    @property
    def scene(self) -> SceneCloud:
        """The scene this view was made in (whoever uses the view holds it)."""
        scene = self._scene()
        if scene is None:
            raise ReferenceError(f"the scene of the view of {self.label!r} was dropped")
        return scene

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
        """True for the tool in the gripper (:func:`common.lib.perception.held.held_label`)."""
        return held_label(self.scene) == self.label

    def toward_camera_xy(self, at: np.ndarray) -> np.ndarray:
        """Unit horizontal direction from ``at`` toward the camera."""
        d = (self.camera - np.asarray(at, dtype=float))[:2]
        return d / np.linalg.norm(d)
