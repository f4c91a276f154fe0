"""Distractors of the ``realistic`` condition: 1–3 everyday objects from a catalogue of ten,
placed on the free table around the task's objects (some within 8 cm of one), never of a
category the task uses.

Placement reads the scene's footprint from a trial compilation of its spec: every non-robot
geom's world-aligned bounding box, with the scene's initial joint states (an open drawer, …).
A distractor's footprint keeps ``CLEARANCE_M`` from every other one; it starts 1 mm above the
table and settles with the scene.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from common.contracts.errors import RobotError
from services.sim_robot.robot_model import ROBOT_ROOT_BODY
from services.sim_robot.scenes import parts
from services.sim_robot.scenes.base import Scene
from services.sim_robot.sensors.rig import category_of


@dataclass(frozen=True)
class Distractor:
    """A catalogue object: category word, geoms (type, half sizes m, local pos m), colour."""

    category: str
    shapes: tuple[tuple[int, tuple[float, ...], tuple[float, float, float]], ...]
    rgb: tuple[float, float, float]
    mass_kg: float
    footprint_m: float  # radius of its xy footprint
    height_m: float  # of its lowest point below the body origin


_B, _C, _S = int(parts.BOX), int(parts.CYLINDER), int(parts.SPHERE)
CATALOGUE: tuple[Distractor, ...] = (
    Distractor(
        "mug",
        ((_C, (0.04, 0.045), (0, 0, 0)), (_B, (0.008, 0.006, 0.025), (0.048, 0, 0))),
        (0.2, 0.45, 0.7),
        0.25,
        0.055,
        0.045,
    ),
    Distractor("can", ((_C, (0.033, 0.06), (0, 0, 0)),), (0.8, 0.1, 0.15), 0.2, 0.035, 0.06),
    Distractor(
        "book", ((_B, (0.1, 0.07, 0.015), (0, 0, 0)),), (0.15, 0.3, 0.55), 0.4, 0.125, 0.015
    ),
    Distractor(
        "box", ((_B, (0.05, 0.04, 0.035), (0, 0, 0)),), (0.7, 0.55, 0.35), 0.15, 0.065, 0.035
    ),
    Distractor(
        "toy",  # a block body with a ball head on top: stands, does not roll
        ((_B, (0.03, 0.025, 0.02), (0, 0, 0)), (_S, (0.018,), (0, 0, 0.036))),
        (0.95, 0.3, 0.6),
        0.08,
        0.04,
        0.02,
    ),
    Distractor("apple", ((_S, (0.035,), (0, 0, 0)),), (0.75, 0.1, 0.12), 0.15, 0.036, 0.035),
    Distractor("lemon", ((_S, (0.03,), (0, 0, 0)),), (0.98, 0.9, 0.2), 0.1, 0.031, 0.03),
    Distractor("bottle", ((_C, (0.03, 0.09), (0, 0, 0)),), (0.3, 0.7, 0.4), 0.3, 0.032, 0.09),
    Distractor(
        "sponge", ((_B, (0.045, 0.03, 0.018), (0, 0, 0)),), (0.95, 0.85, 0.2), 0.03, 0.055, 0.018
    ),
    Distractor(
        "remote", ((_B, (0.09, 0.022, 0.01), (0, 0, 0)),), (0.12, 0.12, 0.14), 0.12, 0.095, 0.01
    ),
)
"""Ten everyday objects (category words as a detector is prompted with them)."""

FRUIT_WORDS = frozenset({"apple", "orange", "lemon", "banana", "pear", "fruit"})
WORKSPACE_X_M = (0.3, 0.85)
WORKSPACE_Y_M = (-0.45, 0.45)
CLEARANCE_M = 0.03
NEAR_M = 0.08


def allowed(scene: Scene) -> list[Distractor]:
    """Catalogue entries of no category the scene uses (no fruit where the task sorts fruit)."""
    used = {category_of(o.label) for o in scene.objects}
    if used & FRUIT_WORDS:
        used |= FRUIT_WORDS
    return [d for d in CATALOGUE if d.category not in used]


def footprints(spec: mujoco.MjSpec, scene: Scene) -> list[tuple[np.ndarray, np.ndarray]]:
    """World-aligned xy boxes (centre, half size; m) of the scene's geoms at its start."""
    model = spec.compile()
    data = mujoco.MjData(model)
    scene.bind(model, data)
    scene.prepare()
    mujoco.mj_forward(model, data)
    skip = parts.body_geoms(model, ROBOT_ROOT_BODY) | parts.body_geoms(model, "table")
    return geom_boxes(model, data, [g for g in range(model.ngeom) if g not in skip])


def geom_boxes(
    model: mujoco.MjModel, data: mujoco.MjData, geoms: list[int]
) -> list[tuple[np.ndarray, np.ndarray]]:
    """World-aligned xy boxes (centre, half size; m) of ``geoms`` in their current pose."""
    boxes = []
    for g in geoms:
        centre, half = _world_box(model, data, g)
        boxes.append((centre[:2], half[:2]))
    return boxes


def _world_box(
    model: mujoco.MjModel, data: mujoco.MjData, geom: int
) -> tuple[np.ndarray, np.ndarray]:
    """World-aligned 3D box (centre, half size; m) of ``geom`` in its current pose."""
    rot = data.geom_xmat[geom].reshape(3, 3)
    centre = data.geom_xpos[geom] + rot @ model.geom_aabb[geom, :3]
    return centre, np.abs(rot) @ model.geom_aabb[geom, 3:]


def distractor_centers(scene: Scene) -> dict[str, np.ndarray]:
    """Test and evaluator only: ``<category>_body_center`` → the centre of each distractor's
    world box (base frame, m), the point a Vision Module's body centre estimates."""
    model, data = scene.model, scene.data
    centers = {}
    for obj in scene.objects:
        if not obj.body.startswith("distractor_"):
            continue
        geoms = sorted(parts.body_geoms(model, obj.body))
        lows, highs = [], []
        for g in geoms:
            centre, half = _world_box(model, data, g)
            lows.append(centre - half)
            highs.append(centre + half)
        if geoms:
            centers[f"{obj.label}_body_center"] = (np.min(lows, 0) + np.max(highs, 0)) / 2
    return centers


def clearance(point: np.ndarray, radius: float, boxes) -> float:
    """Gap (m) between a disc and the nearest box (negative: overlap)."""
    gaps = [np.linalg.norm(np.maximum(np.abs(point - c) - h, 0.0)) - radius for c, h in boxes]
    return min(gaps, default=np.inf)


def _spot(rng: np.random.Generator, item: Distractor, boxes, near: bool) -> np.ndarray:
    r = item.footprint_m
    for _ in range(400):
        point = np.array([rng.uniform(*WORKSPACE_X_M), rng.uniform(*WORKSPACE_Y_M)], dtype=float)
        gap = clearance(point, r, boxes)
        if gap > CLEARANCE_M and (not near or gap < NEAR_M):
            return point
    raise RobotError(f"no free spot for a distractor {item.category!r} of radius {r} m")


def add_clutter(spec: mujoco.MjSpec, scene: Scene, rng: np.random.Generator) -> list[str]:
    """Add 1–3 distractors to ``spec`` (after ``scene.build``); returns their categories."""
    choices = allowed(scene)
    count = int(rng.integers(1, 4))
    picks = [choices[i] for i in rng.choice(len(choices), size=count, replace=False)]
    boxes = footprints(spec, scene)
    added = []
    for k, item in enumerate(picks):
        near = k == 0 or rng.random() < 0.5
        try:
            point = _spot(rng, item, boxes, near)
        except RobotError:
            if not near:
                continue
            try:
                point = _spot(rng, item, boxes, near=False)
            except RobotError:
                continue  # a crowded scene takes fewer distractors
        _add(spec, scene, item, point, float(rng.uniform(-np.pi, np.pi)))
        boxes.append((point, np.full(2, item.footprint_m)))
        added.append(item.category)
    return added


def _add(spec: mujoco.MjSpec, scene: Scene, item: Distractor, xy: np.ndarray, yaw: float) -> None:
    name = f"distractor_{item.category}"
    body = parts.free_body(spec, name, [*xy, item.height_m + 0.001], parts.yaw_quat(yaw))
    rgba = [*item.rgb, 1.0]
    per_geom = item.mass_kg / len(item.shapes)
    for i, (gtype, size, pos) in enumerate(item.shapes):
        rolling = {"condim": 6, "friction": [1.0, 0.01, 0.002]} if gtype == _S else {}
        parts.geom(body, f"{name}_{i}", gtype, size, rgba, pos=pos, mass=per_geom, **rolling)
    scene.add_object(name, item.category)
