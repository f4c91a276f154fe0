"""The scene facts of one view: every visible object measured once, as an artifact.

:func:`measure_scene` measures each visible object with the one object measurer
(:func:`common.lib.perception.extents.object_extents`) and the tool in hand
(:func:`common.lib.perception.held.held_label`); :func:`extents_of` turns a measured object
back into the :class:`~common.lib.perception.extents.ObjectExtents` it came from, bit for bit
(the rule-based agents work from the artifact the language models are shown).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from common.contracts.errors import GroundingError
from common.contracts.scene import Footprint, MeasuredObject, MeasuredScene
from common.lib.perception.extents import NOT_RESTING, ObjectExtents, object_extents
from common.lib.perception.held import held_label
from common.lib.perception.pointcloud import SceneCloud
from common.lib.perception.shapes import OrientedRect


def _pair(values: np.ndarray) -> tuple[float, float]:
    return float(values[0]), float(values[1])


def measured_object(extents: ObjectExtents, *, held: bool = False) -> MeasuredObject:
    """``extents`` as the artifact carries them."""
    rect = extents.footprint
    x, y, z = (float(v) for v in extents.center)
    return MeasuredObject(
        label=extents.label,
        top_z=float(extents.top_z),
        bottom_z=float(extents.bottom_z),
        support_z=float(extents.support_z),
        underside_z=float(extents.underside_z),
        center=(x, y, z),
        footprint=Footprint(
            center=_pair(rect.center),
            axes=(_pair(rect.axes[0]), _pair(rect.axes[1])),
            half=_pair(rect.half),
        ),
        width_m=float(extents.width_m),
        width_yaw=float(extents.width_yaw),
        length_m=float(extents.length_m),
        n_points=int(extents.n_points),
        hidden_by=list(extents.hidden_by),
        held=held,
    )


def extents_of(measured: MeasuredObject) -> ObjectExtents:
    """The :class:`ObjectExtents` ``measured`` was made from."""
    footprint = measured.footprint
    return ObjectExtents(
        label=measured.label,
        top_z=measured.top_z,
        bottom_z=measured.bottom_z,
        support_z=measured.support_z,
        footprint=OrientedRect(
            center=np.array(footprint.center),
            axes=np.array(footprint.axes),
            half=np.array(footprint.half),
        ),
        width_m=measured.width_m,
        width_yaw=measured.width_yaw,
        length_m=measured.length_m,
        n_points=measured.n_points,
        hidden_by=tuple(measured.hidden_by),
    )


def measure_scene(scene: SceneCloud, labels: Iterable[str] | None = None) -> MeasuredScene:
    """Every object of ``labels`` (default: every segment label) measured in ``scene``; the
    table and the robot are what objects stand on and what moves them, not objects."""
    names = sorted(set(scene.observation.labels.values()) if labels is None else set(labels))
    held = held_label(scene)
    objects: list[MeasuredObject] = []
    unmeasured: dict[str, str] = {}
    for label in names:
        if label in NOT_RESTING:
            continue
        try:
            objects.append(measured_object(object_extents(scene, label), held=label == held))
        except GroundingError as exc:
            unmeasured[label] = exc.message
    return MeasuredScene(objects=objects, unmeasured=unmeasured, held=held)
