"""Building blocks shared by the scenes: bodies, containers, contacts, teleporting.

Sizes are MuJoCo half-sizes in metres unless a name says otherwise; positions are in the
base frame; quaternions (w, x, y, z).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import mujoco
import numpy as np

from common.contracts.errors import RobotError
from services.sim_robot.world import contact_kwargs

BOX = mujoco.mjtGeom.mjGEOM_BOX
SPHERE = mujoco.mjtGeom.mjGEOM_SPHERE
CYLINDER = mujoco.mjtGeom.mjGEOM_CYLINDER
CAPSULE = mujoco.mjtGeom.mjGEOM_CAPSULE
ELLIPSOID = mujoco.mjtGeom.mjGEOM_ELLIPSOID
HIDDEN_GROUP = 3  # geoms the camera does not render (see camera.VISIBLE_GEOM_GROUPS)
ROBOT_GEOM = {"contype": 2, "conaffinity": 1}
VISUAL_ONLY = {"contype": 0, "conaffinity": 0}


def yaw_quat(yaw_rad: float) -> list[float]:
    """Quaternion of a rotation by ``yaw_rad`` about world z."""
    return [math.cos(yaw_rad / 2), 0.0, 0.0, math.sin(yaw_rad / 2)]


def axis_angle_quat(axis: Iterable[float], angle_rad: float) -> list[float]:
    """Quaternion of a rotation by ``angle_rad`` about the unit ``axis``."""
    a = np.asarray(list(axis), dtype=float)
    a = a / np.linalg.norm(a)
    s = math.sin(angle_rad / 2)
    return [math.cos(angle_rad / 2), *(a * s).tolist()]


def quat_mul(a: list[float], b: list[float]) -> list[float]:
    """Hamilton product a ⊗ b."""
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    return out.tolist()


def free_body(spec: mujoco.MjSpec, name: str, pos: Iterable[float], quat=None) -> mujoco.MjsBody:
    """A body with a free joint (an object that can be picked up, pushed, dropped)."""
    body = spec.worldbody.add_body(name=name, pos=list(pos), quat=quat or [1, 0, 0, 0])
    body.add_freejoint(name=f"{name}_free")
    return body


def static_body(spec: mujoco.MjSpec, name: str, pos: Iterable[float], quat=None) -> mujoco.MjsBody:
    """A body fixed to the world (containers, furniture)."""
    return spec.worldbody.add_body(name=name, pos=list(pos), quat=quat or [1, 0, 0, 0])


def geom(  # noqa: PLR0917 - builders read best as geom(body, name, type, size, rgba)
    body: mujoco.MjsBody,
    name: str,
    gtype,
    size,
    rgba,
    pos=(0, 0, 0),
    quat=None,
    mass: float | None = None,
    friction: float | list[float] = 1.0,
    **extra,
) -> mujoco.MjsGeom:
    """A colliding geom with the house contact settings (``extra`` overrides them).

    ``friction`` is the sliding coefficient, or the full (slide, torsion, roll) triple.
    """
    kwargs = contact_kwargs()
    kwargs["friction"] = list(friction) if isinstance(friction, list) else [friction, 0.01, 0.0005]
    kwargs |= extra
    if mass is not None:
        kwargs["mass"] = mass
    size = list(size) + [0.0] * (3 - len(list(size)))
    return body.add_geom(
        name=name,
        type=gtype,
        size=size,
        rgba=list(rgba),
        pos=list(pos),
        quat=quat or [1, 0, 0, 0],
        **kwargs,
    )


def open_box(  # noqa: PLR0917 - a container is its footprint, height, wall, colour
    body: mujoco.MjsBody,
    prefix: str,
    inner_half_xy: tuple[float, float],
    height: float,
    wall: float,
    rgba,
    open_side: str | None = None,
    mass: float | None = None,
    floor: float | None = None,
) -> None:
    """A container: floor plus walls around an inner ``2·hx × 2·hy`` footprint.

    The floor's top is at ``floor`` (default: ``wall``) above the body origin; walls reach
    ``height``. ``open_side`` in {"+x", "-x", "+y", "-y"} leaves that wall out (a dustpan's
    lip).
    """
    hx, hy = inner_half_xy
    floor = wall if floor is None else floor
    part_mass = None if mass is None else mass / 5.0
    geom(
        body,
        f"{prefix}_floor",
        BOX,
        [hx + wall, hy + wall, floor / 2],
        rgba,
        pos=[0, 0, floor / 2],
        mass=part_mass,
    )
    walls = {
        "+x": ([wall / 2, hy + wall, height / 2], [hx + wall / 2, 0, height / 2]),
        "-x": ([wall / 2, hy + wall, height / 2], [-hx - wall / 2, 0, height / 2]),
        "+y": ([hx, wall / 2, height / 2], [0, hy + wall / 2, height / 2]),
        "-y": ([hx, wall / 2, height / 2], [0, -hy - wall / 2, height / 2]),
    }
    for side, (size, pos) in walls.items():
        if side != open_side:
            geom(body, f"{prefix}_wall{side}", BOX, size, rgba, pos=pos, mass=part_mass)


def ring(  # noqa: PLR0917 - a round container is radius, height, wall, colour
    body: mujoco.MjsBody,
    prefix: str,
    radius: float,
    height: float,
    wall: float,
    rgba,
    segments: int = 12,
) -> None:
    """A round container (bowl, cup): a floor disc and ``segments`` wall boxes."""
    geom(body, f"{prefix}_floor", CYLINDER, [radius + wall, wall / 2], rgba, pos=[0, 0, wall / 2])
    half_len = (radius + wall) * math.tan(math.pi / segments) + 0.001
    for i in range(segments):
        a = 2 * math.pi * i / segments
        geom(
            body,
            f"{prefix}_wall{i}",
            BOX,
            [wall / 2, half_len, height / 2],
            rgba,
            pos=[(radius + wall / 2) * math.cos(a), (radius + wall / 2) * math.sin(a), height / 2],
            quat=yaw_quat(a),
        )


def body_pos(data: mujoco.MjData, name: str) -> np.ndarray:
    """World position of a body's frame (m)."""
    return data.body(name).xpos.copy()


def body_rot(data: mujoco.MjData, name: str) -> np.ndarray:
    """World rotation matrix of a body's frame."""
    return data.body(name).xmat.reshape(3, 3).copy()


def local_to_world(data: mujoco.MjData, body: str, local: Iterable[float]) -> np.ndarray:
    """A point given in a body's frame, in the base frame."""
    return body_pos(data, body) + body_rot(data, body) @ np.asarray(list(local), dtype=float)


def world_to_local(data: mujoco.MjData, body: str, point: np.ndarray) -> np.ndarray:
    """A base-frame point in a body's frame."""
    return body_rot(data, body).T @ (np.asarray(point) - body_pos(data, body))


def body_geoms(model: mujoco.MjModel, body_name: str, subtree: bool = True) -> set[int]:
    """Geom ids of a body (and, by default, of every body below it)."""
    root = model.body(body_name).id
    bodies = {root}
    if subtree:
        for b in range(model.nbody):
            parent = b
            while parent not in (0, root):
                parent = int(model.body_parentid[parent])
            if parent == root:
                bodies.add(b)
    return {g for g in range(model.ngeom) if int(model.geom_bodyid[g]) in bodies}


def contact_force(
    model: mujoco.MjModel, data: mujoco.MjData, geoms_a: set[int], geoms_b: set[int]
) -> float:
    """Total normal force (N) of the active contacts between two geom sets."""
    total = 0.0
    wrench = np.zeros(6)
    for i in range(data.ncon):
        c = data.contact[i]
        g1, g2 = int(c.geom1), int(c.geom2)
        if (g1 in geoms_a and g2 in geoms_b) or (g1 in geoms_b and g2 in geoms_a):
            mujoco.mj_contactForce(model, data, i, wrench)
            total += abs(float(wrench[0]))
    return total


def touching(data: mujoco.MjData, geoms_a: set[int], geoms_b: set[int]) -> bool:
    """True if any contact joins the two geom sets (penetration or within margin)."""
    for i in range(data.ncon):
        c = data.contact[i]
        g1, g2 = int(c.geom1), int(c.geom2)
        if (
            (g1 in geoms_a and g2 in geoms_b) or (g1 in geoms_b and g2 in geoms_a)
        ) and c.dist < 0.001:
            return True
    return False


def teleport(
    model: mujoco.MjModel, data: mujoco.MjData, body: str, pos: Iterable[float], quat=None
) -> None:
    """Test helper: put a free body at a position (and orientation, if given), at rest."""
    joint = model.body(body).jntadr[0]
    adr, dof = model.jnt_qposadr[joint], model.jnt_dofadr[joint]
    data.qpos[adr : adr + 3] = list(pos)
    if quat is not None:
        data.qpos[adr + 3 : adr + 7] = quat
    data.qvel[dof : dof + 6] = 0.0
    mujoco.mj_forward(model, data)


def body_speed(model: mujoco.MjModel, data: mujoco.MjData, body: str) -> float:
    """Linear speed (m/s) of a free body's origin."""
    joint = model.body(body).jntadr[0]
    dof = model.jnt_dofadr[joint]
    return float(np.linalg.norm(data.qvel[dof : dof + 3]))


def inside_box(
    local_point: np.ndarray,
    half_xy: tuple[float, float],
    z_range: tuple[float, float],
    margin: float = 0.0,
) -> bool:
    """True if a point (in a container's frame) lies in its inner volume."""
    x, y, z = local_point
    return (
        abs(x) <= half_xy[0] - margin
        and abs(y) <= half_xy[1] - margin
        and z_range[0] <= z <= z_range[1]
    )


def pick_colour(rng: np.random.Generator, palette: dict[str, tuple[float, float, float]]):
    """A (name, rgba) pair drawn from a palette."""
    name = list(palette)[int(rng.integers(len(palette)))]
    return name, [*palette[name], 1.0]


def place_apart(
    rng: np.random.Generator,
    radii: list[float],
    x_range=(0.4, 0.72),
    y_range=(-0.28, 0.28),
    tries: int = 2000,
) -> list[np.ndarray]:
    """Rejection-sample xy positions so that discs of the given radii do not overlap."""
    for _ in range(tries):
        points: list[np.ndarray] = []
        for r in radii:
            for _ in range(200):
                p = np.array(
                    [
                        rng.uniform(x_range[0] + r, x_range[1] - r),
                        rng.uniform(y_range[0] + r, y_range[1] - r),
                    ]
                )
                if all(
                    np.linalg.norm(p - q) > r + rq + 0.02
                    for q, rq in zip(points, radii, strict=False)
                ):
                    points.append(p)
                    break
            else:
                break
        if len(points) == len(radii):
            return points
    raise RobotError(
        f"cannot place {len(radii)} objects of radii {radii} apart",
        hint="widen the placement ranges of the scene",
    )
