"""The impedance set-point the executor integrates from the composed twist, and its command.

Every tick ``x_ref ← x_ref + twist · dt`` (position; orientation by the exponential map).
Three rules keep it honest:

* along each force direction the set-point follows the measured TCP (the robot removes motion
  stiffness there; a stale set-point would make the TCP jump when the force row ends);
* it never leads the measured TCP by more than ``setpoint_lead_m`` (and never by more than
  :data:`BLOCKED_FORCE_FRACTION` of ``max_force_n / stiffness``, so that a blocked set-point
  pushes well below the envelope's force limit, damping and impacts included) or
  ``setpoint_lead_rad`` — it cannot wind up;
* directions no objective claims get zero twist, so the set-point is unchanged there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from common.contracts.base import Pose
from common.contracts.robot import GripperCommand, RobotCommand, SafetyEnvelope
from common.lib.control.composition import TaskCommand
from common.lib.control.objective import GripperAction
from common.lib.geometry import (
    arrays_to_pose,
    clip_norm,
    matrix_to_rotvec,
    pose_to_arrays,
    rotvec_to_matrix,
    vector_norm,
)
from common.runtime.settings import ExecutorSettings

BLOCKED_FORCE_FRACTION = 0.6
"""A blocked set-point pushes with at most this fraction of ``max_force_n`` (elastic part)."""


def stiffness(settings: ExecutorSettings) -> tuple[float, float, float, float, float, float]:
    """Per-axis Cartesian stiffness (N/m ×3, N·m/rad ×3): stiff in every motion direction."""
    k_t = settings.translational_stiffness_n_per_m
    k_r = settings.rotational_stiffness_nm_per_rad
    return (k_t, k_t, k_t, k_r, k_r, k_r)


def gripper_command(
    action: GripperAction,
    settings: ExecutorSettings,
    envelope: SafetyEnvelope,
    width_m: float | None = None,
) -> GripperCommand:
    """Open (to ``width_m`` between the fingers, m; None: all the way), or close with the
    configured squeeze capped by the envelope."""
    return GripperCommand(
        action=action,
        force_n=min(settings.grip_force_n, envelope.max_grip_force_n),
        width_m=width_m if action == "open" else None,
    )


def hold_command(
    pose: Pose,
    action: GripperAction,
    settings: ExecutorSettings,
    envelope: SafetyEnvelope,
    width_m: float | None = None,
) -> RobotCommand:
    """Hold ``pose`` with no force control and the gripper as it is (the safe stop)."""
    return RobotCommand(
        tcp_target=pose,
        stiffness=stiffness(settings),
        gripper=gripper_command(action, settings, envelope, width_m),
        envelope=envelope,
    )


@dataclass
class SetPoint:
    """Virtual TCP set-point (base frame): position (m) and rotation matrix."""

    position: np.ndarray
    rotation: np.ndarray

    @classmethod
    def at(cls, pose: Pose) -> SetPoint:
        """A set-point on a measured pose."""
        position, rotation = pose_to_arrays(pose)
        return cls(position=position, rotation=rotation)

    def pose(self) -> Pose:
        """The set-point as a :class:`Pose`."""
        return arrays_to_pose(self.position, self.rotation)

    def advance(
        self,
        command: TaskCommand,
        measured: Pose,
        dt_s: float,
        settings: ExecutorSettings,
        envelope: SafetyEnvelope,
    ) -> None:
        """Integrate one tick of ``command`` and apply the rules of the module docstring."""
        p_meas, r_meas = pose_to_arrays(measured)
        position = self.position + command.linear_mps * dt_s
        directions = command.force_directions
        position = position + directions.T @ (directions @ (p_meas - position))
        lead = min(
            settings.setpoint_lead_m,
            BLOCKED_FORCE_FRACTION
            * envelope.max_force_n
            / settings.translational_stiffness_n_per_m,
        )
        self.position = p_meas + clip_norm(position - p_meas, lead)
        rotation = rotvec_to_matrix(command.angular_radps * dt_s) @ self.rotation
        offset = clip_norm(matrix_to_rotvec(rotation @ r_meas.T), settings.setpoint_lead_rad)
        self.rotation = rotvec_to_matrix(offset) @ r_meas

    def command(
        self,
        task: TaskCommand,
        action: GripperAction,
        settings: ExecutorSettings,
        envelope: SafetyEnvelope,
        width_m: float | None = None,
    ) -> RobotCommand:
        """The robot command for this set-point, force subspace and gripper action (an
        opening stops with the fingers ``width_m`` apart, m)."""
        forces = task.force_n
        total = vector_norm(forces)
        if total > envelope.max_force_n:
            forces = forces * (envelope.max_force_n / total)
        return RobotCommand(
            tcp_target=self.pose(),
            stiffness=stiffness(settings),
            force_directions=[tuple(float(c) for c in d) for d in task.force_directions],
            force_n=[float(f) for f in forces],
            gripper=gripper_command(action, settings, envelope, width_m),
            envelope=envelope,
        )
