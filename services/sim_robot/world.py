"""The MuJoCo world around the robot: physics options, table, light, the fixed camera.

A scene adds its objects to the spec returned by :func:`base_world_spec`; the robot part
comes unchanged from the one description file (``robot_model.ROBOT_XML``).

Collision groups: world objects use ``contype=1, conaffinity=1``; robot geoms
``contype=2, conaffinity=1`` — the robot touches objects and the table, never itself.
Contacts that slide under a light press (fingertips on the table, tool faces on their work
surface) are explicit pairs made by :func:`add_sliding_pair`.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from services.sim_robot.robot_model import load_robot_spec
from services.sim_robot.sensors.camera import scaled_fovy_deg
from services.sim_robot.sensors.rig import SensingRig

TABLE_HALF_SIZE_M = (0.65, 0.6, 0.02)
TABLE_CENTER_XY_M = (0.35, 0.0)
TABLE_BODY = "table"
CAMERA_NAME = "scene_camera"
CAMERA_POSITION_M = np.array([1.25, 0.45, 0.85])
CAMERA_LOOK_AT_M = np.array([0.52, -0.02, 0.04])
CAMERA_FOVY_DEG = 50.0

# Contact settings measured to make grasps hold (LIBRARY-NOTES: elliptic cone, impratio 10,
# stiff contacts); objects use them through :func:`contact_kwargs`.
OBJECT_SOLREF = (0.004, 1.0)
OBJECT_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)

# Sliding contacts under a light press (fingertips on the table, a tool's face on its work
# surface) are explicit pairs with their own settings. MuJoCo's convex contact model trades
# normal force against slip: a contact sliding at v separates at about mu * v / tau_f per
# step (tau_f: time constant of the friction rows), and a 5 N press on an arm of ~8 kg
# effective mass cannot pull it back within a step, so with the grasp settings above the
# fingertips hopped (a pressed 8 kg block sliding at 5 cm/s was off the table 97% of the
# steps; the fingertips 80-90%). A long friction time constant keeps the Coulomb limit
# (mu * N while sliding) but makes friction resist slip *acceleration* instead of removing
# the slip velocity within a step, which removes the separation; a compliant normal (the
# fingertip sinks 0.24 mm at 5 N, 0.55 mm at 20 N, like a rubber pad) rides out the ~30 um
# the arm rises when a slide starts.
SLIDING_SOLREF = (0.04, 1.0)
SLIDING_SOLREFFRICTION = (0.5, 1.0)
"""0.5 s: below 0.2 s the fingertips hop again; a longer constant lets a sub-limit sideways
load creep (at 60% of the Coulomb limit: 0.6 mm/s at 0.5 s, 6 mm/s at 5 s)."""
TOOL_FACE_FRICTION_TIMECONST_S = 5.0
"""Tool faces (iron sole, eraser felt, ...) are large flat boxes that need the longer constant
to glide without dropouts; their creep does not matter (the arm holds the tool)."""
FINGERTIP_TABLE_FRICTION = 0.5
"""Fingertip on the table top. At 0.8-1.2 (the pads' rubber) the drag of a slide along +x,
-y or the diagonal lifts the fingertips through the arm's inertia coupling while the slide
starts: the 5 N press swung by 1.7-4 N with every controller variant tried (x = 0.42 m)."""
FINGERTIPS = ("finger_left_tip", "finger_right_tip")


@dataclass(frozen=True)
class PhysicsOptions:
    """Integrator settings shared by every scene."""

    timestep_s: float = 0.002
    noslip_iterations: int = 4
    impratio: float = 10.0


def look_at_quat(position: np.ndarray, target: np.ndarray) -> np.ndarray:
    """MuJoCo camera quaternion (w, x, y, z) looking from ``position`` at ``target``, z up.

    MuJoCo cameras look along their −z axis with +y up in the image.
    """
    forward = target - position
    forward = forward / np.linalg.norm(forward)
    right = np.cross(forward, np.array([0.0, 0.0, 1.0]))
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rotation = np.column_stack([right, up, -forward])
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rotation.flatten())
    return quat


def contact_kwargs(friction: float = 1.0, condim: int = 4) -> dict:
    """Geom attributes for a graspable/contacting object (stiff, high-friction contact)."""
    return {
        "contype": 1,
        "conaffinity": 1,
        "condim": condim,
        "friction": [friction, 0.01, 0.0005],
        "solref": list(OBJECT_SOLREF),
        "solimp": list(OBJECT_SOLIMP),
    }


def add_sliding_pair(  # noqa: PLR0917 - a contact is its two geoms and its coefficients
    spec: mujoco.MjSpec,
    geom1: str,
    geom2: str,
    friction: float,
    torsion: float = 0.005,
    friction_timeconst_s: float = SLIDING_SOLREFFRICTION[0],
) -> None:
    """Declare the contact of two geoms as a sliding contact (see ``SLIDING_SOLREF``).

    ``friction`` is the sliding coefficient; ``torsion`` (m) the torsional one;
    ``friction_timeconst_s`` the time constant of the friction rows. An explicit pair
    replaces the geoms' automatic contact.
    """
    spec.add_pair(
        geomname1=geom1,
        geomname2=geom2,
        condim=4,
        friction=[friction, friction, torsion, 0.0001, 0.0001],
        solref=list(SLIDING_SOLREF),
        solreffriction=[friction_timeconst_s, SLIDING_SOLREFFRICTION[1]],
        solimp=list(OBJECT_SOLIMP),
    )


def base_world_spec(
    options: PhysicsOptions, width: int = 640, height: int = 480, rig: SensingRig | None = None
) -> mujoco.MjSpec:
    """Robot + table + lights + camera, with the physics options set.

    Without ``rig`` (the ``ideal`` condition) the lights and the camera are the nominal ones;
    with it, the rig's lights and camera mount (pose and focal length) of its seed.
    """
    spec = load_robot_spec()
    spec.modelname = "gta2_world"
    opt = spec.option
    opt.timestep = options.timestep_s
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    opt.impratio = options.impratio
    opt.noslip_iterations = options.noslip_iterations
    spec.visual.global_.offwidth = max(width, 640)
    spec.visual.global_.offheight = max(height, 480)
    spec.visual.quality.shadowsize = 1024
    spec.visual.map.znear = 0.01
    spec.visual.map.zfar = 50.0
    world = spec.worldbody
    table = world.add_body(name=TABLE_BODY, pos=[*TABLE_CENTER_XY_M, -TABLE_HALF_SIZE_M[2]])
    table.add_geom(
        name="table_top",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=list(TABLE_HALF_SIZE_M),
        rgba=[0.62, 0.5, 0.38, 1.0],
        **contact_kwargs(friction=0.8, condim=3),
    )
    for tip in FINGERTIPS:
        add_sliding_pair(spec, tip, "table_top", FINGERTIP_TABLE_FRICTION)
    if rig is None:
        _add_nominal_lights_and_camera(world)
    else:
        _add_rig_lights_and_camera(world, rig)
    return spec


def _add_nominal_lights_and_camera(world: mujoco.MjsBody) -> None:
    """The ``ideal`` condition's key and fill lights and its fixed, calibrated camera."""
    world.add_light(
        name="key_light",
        pos=[0.6, -0.4, 2.0],
        dir=[-0.1, 0.2, -1.0],
        castshadow=True,
        diffuse=[0.7, 0.7, 0.7],
    )
    world.add_light(
        name="fill_light",
        pos=[1.5, 0.5, 1.5],
        dir=[-1.0, -0.3, -1.0],
        castshadow=False,
        diffuse=[0.35, 0.35, 0.35],
    )
    world.add_camera(
        name=CAMERA_NAME,
        pos=CAMERA_POSITION_M.tolist(),
        quat=look_at_quat(CAMERA_POSITION_M, CAMERA_LOOK_AT_M).tolist(),
        fovy=CAMERA_FOVY_DEG,
    )


def _add_rig_lights_and_camera(world: mujoco.MjsBody, rig: SensingRig) -> None:
    """The ``realistic`` condition's lights and camera mount (pose, focal length) of a seed."""
    for light in rig.lights:
        world.add_light(
            name=light.name,
            pos=list(light.position_m),
            dir=list(light.direction),
            castshadow=light.cast_shadow,
            diffuse=[light.diffuse] * 3,
        )
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rig.mount.rotation().flatten())
    world.add_camera(
        name=CAMERA_NAME,
        pos=rig.mount.position_m.tolist(),
        quat=quat.tolist(),
        fovy=scaled_fovy_deg(CAMERA_FOVY_DEG, rig.mount.focal_scale),
    )
