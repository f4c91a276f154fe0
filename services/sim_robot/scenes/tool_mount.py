"""Tools mounted in the gripper: the tool body at the TCP, its parts, its payload.

The tool is a child body of the gripper at the TCP, its handle between the closed fingers;
the controller compensates its mass as a payload. Tool frame = TCP frame: z = approach (the
working face is further along +z), y = pinch, x = y × z.
"""

from __future__ import annotations

import mujoco
import numpy as np

from services.sim_robot.robot_model import GRIPPER_BODY, TOOL_MOUNT_SITE, Payload
from services.sim_robot.scenes import parts

HANDLE_HALF = (0.015, 0.012, 0.02)  # handle box between the finger pads (x, pinch y, z)
HANDLE_GEOM = {"contype": 0, "conaffinity": 0}  # touches only the fingers, through pairs
FINGER_PADS = ("finger_left_pad", "finger_right_pad")


def mount_tool(spec: mujoco.MjSpec, name: str, rgba) -> mujoco.MjsBody:
    """A tool body at the TCP, its handle pinched by the fingers."""
    gripper = spec.body(GRIPPER_BODY)
    mount = next(s for s in spec.sites if s.name == TOOL_MOUNT_SITE)
    body = gripper.add_body(name=name, pos=list(mount.pos))
    body.add_geom(
        name=f"{name}_handle",
        type=parts.BOX,
        size=list(HANDLE_HALF),
        rgba=list(rgba),
        mass=0.05,
        pos=[0, 0, -0.01],
        **HANDLE_GEOM,
    )
    # The tool is welded to the gripper, so MuJoCo's parent filter would drop finger contacts:
    # explicit pairs let the fingers really close on the handle.
    for pad in FINGER_PADS:
        spec.add_pair(
            geomname1=f"{name}_handle",
            geomname2=pad,
            condim=4,
            friction=[1.0, 1.0, 0.01, 0.001, 0.001],
        )
    return body


def tool_part(  # noqa: PLR0917 - a tool part is size, position, colour, mass
    body: mujoco.MjsBody, name: str, size, pos, rgba, mass: float, friction: float = 0.5
) -> mujoco.MjsGeom:
    """A working part of a tool: a box that collides with the world like the robot does."""
    return body.add_geom(
        name=name,
        type=parts.BOX,
        size=list(size),
        pos=list(pos),
        rgba=list(rgba),
        mass=mass,
        friction=[friction, 0.01, 0.0005],
        condim=3,
        **parts.ROBOT_GEOM,
    )


def tool_payload(
    parts_mass: list[tuple[float, tuple[float, float, float]]], mount_z: float
) -> Payload:
    """Payload from (mass kg, position in the tool frame) pairs, as an operator would enter
    it; the tool frame is the flange frame shifted by ``mount_z`` along z."""
    total = sum(m for m, _ in parts_mass)
    com = sum(m * np.asarray(p, dtype=float) for m, p in parts_mass) / total
    com[2] += mount_z
    return Payload(
        mass_kg=total,
        com_flange_m=tuple(float(c) for c in com),
        inertia_kgm2=np.eye(3) * total * 0.002,
    )


def mount_z(spec: mujoco.MjSpec) -> float:
    return float(next(s for s in spec.sites if s.name == TOOL_MOUNT_SITE).pos[2])
