"""Stored observations as the agents and the Vision Module read them, built once per process.

A :class:`SceneView` is an observation read from the store as the pipeline sees it
(:func:`as_seen`: its camera pose levelled to the work table, its repeated labels' instances
named) and its depth back-projected
(:class:`~common.lib.perception.pointcloud.SceneCloud`, whose memo keeps what is derived from
it). :class:`SceneViews` keeps the recent ones by (run id, observation version) — a committed
version never changes — so the roles of one process share one view, and a service can
:meth:`~SceneViews.prefetch` a view when the observation is announced, while the stages before
its own still run.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, TypeVar

from common.contracts.base import Pose
from common.contracts.errors import Gta2Error
from common.contracts.observation import Observation
from common.lib.perception.calibration import level_to_table
from common.lib.perception.glyphs import templates
from common.lib.perception.instances import name_instances
from common.lib.perception.pointcloud import SceneCloud
from common.runtime.lru import LruCache
from common.runtime.store_client import StoreClient

log = logging.getLogger(__name__)
V = TypeVar("V")


class Once(Generic[V]):
    """``build()`` run by the first caller of :meth:`value`; later callers wait for it and
    share the result. A failed build is not kept: the next caller tries again."""

    def __init__(self, build: Callable[[], V]) -> None:
        self._build = build
        self._lock = threading.Lock()
        self._built = False
        self._value: V | None = None

    def value(self) -> V:
        with self._lock:
            if not self._built:
                self._value = self._build()
                self._built = True
            return self._value  # type: ignore[return-value]


def as_seen(
    observation: Observation, table_z_m: float, levelled: Pose | None = None
) -> Observation:
    """``observation`` as the agents and the Vision Module read it: the camera pose levelled
    to the work table at ``table_z_m`` (:func:`~common.lib.perception.calibration.level_to_table`;
    ``levelled``: a pose already levelled for the same camera's same report), then the
    instances of repeated labels named (the letters on blocks are read from top faces
    rectified by that pose)."""
    if levelled is not None:
        level = observation.model_copy(update={"camera_pose": levelled})
    else:
        level = level_to_table(observation, table_z_m)
    return name_instances(level)


@dataclass(frozen=True)
class SceneView:
    """One observation with its instances named, and its cloud (base frame, m)."""

    observation: Observation
    cloud: SceneCloud


class SceneViews:
    """Recent scene views by (run id, observation version), shared by a process's stages."""

    def __init__(self, store: StoreClient, size: int, table_z_m: float = 0.0) -> None:
        self.store = store
        self.table_z_m = table_z_m
        self._views: LruCache[tuple[str, int], Once[SceneView]] = LruCache(size)
        self._levelled: LruCache[tuple[str, tuple, tuple], Pose] = LruCache(size)

    def warm(self) -> None:
        """Build, on a background thread, what every view needs once per process (the letter
        templates that read the blocks' faces, ~150 ms), so the first run does not wait."""
        threading.Thread(target=templates, name="warm-views", daemon=True).start()

    def get(self, run_id: str, version: int) -> SceneView:
        """The view of one stored observation version (read and built on first use)."""

        def build() -> SceneView:
            observation = self.store.read(run_id, "observation", version).content
            assert isinstance(observation, Observation)
            # A re-observation by the same camera reports the same pose: its calibration
            # error is the same, so the levelling found for the first one holds for it.
            pose = observation.camera_pose
            reported = (run_id, tuple(pose.position), tuple(pose.quaternion))
            seen = as_seen(observation, self.table_z_m, self._levelled.get(reported))
            self._levelled.put(reported, seen.camera_pose)
            return SceneView(seen, SceneCloud(seen))

        return self._views.get_or_create((run_id, version), lambda: Once(build)).value()

    def prefetch(self, run_id: str, version: int) -> None:
        """Build the view on a background thread (a failure is logged; :meth:`get` retries)."""

        def build() -> None:
            try:
                self.get(run_id, version)
            except Gta2Error as exc:
                log.info("prefetching observation v%d of %s failed: %s", version, run_id, exc)

        threading.Thread(target=build, name=f"prefetch:{run_id}", daemon=True).start()
