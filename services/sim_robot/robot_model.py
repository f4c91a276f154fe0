"""One robot description, two consumers: the MJCF file MuJoCo loads and the pinocchio model.

``assets/ur5e_gripper.xml`` is the only description of the arm and gripper. MuJoCo loads it
through :func:`load_robot_spec` (the scene is added around it); the controller's pinocchio
model is built from the *same file* by :class:`RobotModel` (``pin.buildModelFromMJCF``), with
the finger joints locked, so kinematics, masses and inertias cannot drift apart.

Frames: base frame = world frame (z up, x into the workspace). The TCP site sits between the
fingertips; its axes are z = approach, y = pinch (finger closing), x = y × z.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from common.contracts.errors import RobotError

ROBOT_XML = Path(__file__).resolve().parent / "assets" / "ur5e_gripper.xml"
ARM_JOINTS = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
FINGER_JOINTS = ("finger_left_joint", "finger_right_joint")
ARM_ACTUATORS = tuple(name.replace("_joint", "_motor") for name in ARM_JOINTS)
GRIPPER_ACTUATOR = "gripper_motor"
TCP_SITE = "tcp"
FT_SITE = "ft_sensor"
TOOL_MOUNT_SITE = "tool_mount"
GRIPPER_BODY = "gripper"
ROBOT_ROOT_BODY = "base"
FINGER_HALF_STROKE_M = 0.0425
"""Each finger travels 0–42.5 mm: the jaw opening (gripper width) is twice the joint value."""

HOME_TCP_POSITION_M = np.array([0.35, 0.0, 0.40])
HOME_TCP_ROTATION = np.array([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])
"""Home: approach (eef z) straight down, pinch (eef y) along world y."""
_HOME_IK_SEED = np.array([-0.39, -1.96, 1.76, -1.37, -1.57, 1.18])  # elbow up, out of view


@dataclass(frozen=True)
class Payload:
    """A rigid load carried by the wrist beyond the gripper (a mounted tool).

    ``mass_kg`` and ``com_flange_m`` (centre of mass in the flange frame, m) are what a robot
    operator would enter as the payload; ``inertia_kgm2`` is the 3×3 inertia about the COM.
    """

    mass_kg: float
    com_flange_m: tuple[float, float, float]
    inertia_kgm2: np.ndarray = field(default_factory=lambda: np.eye(3) * 1e-5)


def load_robot_spec() -> mujoco.MjSpec:
    """The robot description as a MuJoCo spec (the world is built around it)."""
    return mujoco.MjSpec.from_file(str(ROBOT_XML))


class RobotModel:
    """The pinocchio model of the arm (fingers locked), built from :data:`ROBOT_XML`.

    The gripper's mass and any :class:`Payload` are lumped on the last joint, so gravity
    compensation covers arm, gripper and mounted tool. ``tool_mass_kg``/``tool_com_flange_m``
    describe everything beyond the F/T sensor (gripper + fingers + payload), used to remove
    the tool's weight from the sensor reading.
    """

    def __init__(self, payload: Payload | None = None) -> None:
        full = pin.buildModelFromMJCF(str(ROBOT_XML))
        lock_ids = [full.getJointId(name) for name in FINGER_JOINTS]
        q_ref = pin.neutral(full)
        for jid in lock_ids:
            q_ref[full.joints[jid].idx_q] = FINGER_HALF_STROKE_M / 2
        self.tool_inertia = _tool_inertia(full, q_ref)
        model = pin.buildReducedModel(full, lock_ids, q_ref)
        if payload is not None:
            self.tool_inertia = self.tool_inertia + _payload_inertia(payload)
            last = model.getJointId(ARM_JOINTS[-1])
            model.inertias[last] = model.inertias[last] + _payload_inertia(payload)
        self.model = model
        self.data = model.createData()
        self.tcp_frame = model.getFrameId(TCP_SITE)
        self.ft_frame = model.getFrameId(FT_SITE)
        self.flange_joint = model.getJointId(ARM_JOINTS[-1])
        self.lower_limits = model.lowerPositionLimit.copy()
        self.upper_limits = model.upperPositionLimit.copy()
        self.tcp_in_flange = model.frames[self.tcp_frame].placement.copy()
        self.ft_in_flange = model.frames[self.ft_frame].placement.copy()
        self.tool_mass_kg = float(self.tool_inertia.mass)
        """Mass beyond the wrist F/T sensor (gripper, fingers, payload), kg."""
        self.tool_com_flange_m = np.array(self.tool_inertia.lever)
        """Centre of mass of everything beyond the F/T sensor, flange frame, m."""
        # The same in the sensor frame, and the sensor's orientation relative to the TCP (the
        # controller has the TCP pose at hand every tick).
        self.tool_com_in_ft_m = self.ft_in_flange.actInv(self.tool_com_flange_m)
        self.tcp_in_ft_m = self.ft_in_flange.actInv(self.tcp_in_flange.translation)
        self.ft_in_tcp_rotation = self.tcp_in_flange.rotation.T @ self.ft_in_flange.rotation

    def tcp_pose(self, q: np.ndarray) -> pin.SE3:
        """Forward kinematics of the TCP (base frame) at joint positions ``q`` (rad)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.tcp_frame].copy()

    def inverse_kinematics(
        self, target: pin.SE3, q_seed: np.ndarray, iterations: int = 200, tol: float = 1e-9
    ) -> np.ndarray:
        """Damped least-squares IK of the TCP to ``target`` (base frame) from ``q_seed``."""
        q = np.array(q_seed, dtype=float)
        for _ in range(iterations):
            pin.framesForwardKinematics(self.model, self.data, q)
            error = pin.log6(self.data.oMf[self.tcp_frame].actInv(target)).vector
            if float(error @ error) < tol * tol:
                return q
            jac = pin.computeFrameJacobian(self.model, self.data, q, self.tcp_frame, pin.LOCAL)
            q = q + np.linalg.solve(jac.T @ jac + 1e-8 * np.eye(6), jac.T @ error)
        raise RobotError(
            f"IK did not converge to {target.translation.round(3).tolist()} "
            f"(residual {np.linalg.norm(error):.2e})",
            hint="the pose may be out of reach of the UR5e",
        )

    def home_configuration(self) -> np.ndarray:
        """Joint positions (rad) of the home pose: TCP at (0.35, 0, 0.40) m, approach down."""
        return self.inverse_kinematics(
            pin.SE3(HOME_TCP_ROTATION, HOME_TCP_POSITION_M), _HOME_IK_SEED
        )


def _tool_inertia(full: pin.Model, q_ref: np.ndarray) -> pin.Inertia:
    """Gripper body + fingers, expressed in the flange (last arm joint) frame.

    pinocchio merges the fixed gripper body into the last link, so its explicit
    ``<inertial>`` is read from the same description file; the fingers are joints of ``full``.
    """
    body = load_robot_spec().body(GRIPPER_BODY)
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, np.asarray(body.iquat, dtype=float))
    rotation = rotation.reshape(3, 3)
    total = pin.Inertia(
        float(body.mass),
        np.asarray(body.ipos, dtype=float),
        rotation @ np.diag(np.asarray(body.inertia, dtype=float)) @ rotation.T,
    )
    data = full.createData()
    pin.forwardKinematics(full, data, q_ref)
    flange = data.oMi[full.getJointId(ARM_JOINTS[-1])]
    for name in FINGER_JOINTS:
        jid = full.getJointId(name)
        total = total + flange.actInv(data.oMi[jid]).act(full.inertias[jid])
    return total


def _payload_inertia(payload: Payload) -> pin.Inertia:
    return pin.Inertia(
        payload.mass_kg, np.array(payload.com_flange_m), np.asarray(payload.inertia_kgm2)
    )
