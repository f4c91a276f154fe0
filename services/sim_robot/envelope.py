"""The safety envelope, enforced on every command: clamp, never refuse, and say what was hit.

* the TCP target is clamped into the workspace box;
* the set-point moves toward the target no faster than the envelope's linear and angular
  speeds (a command that asks for more is reported as a speed violation);
* desired forces are clamped to ``max_force_n``, the grip force to ``max_grip_force_n``;
* stiffnesses are clamped to what the controller can render stably at the physics rate.

Violations are short strings such as ``"speed 0.90 > 0.50 m/s"``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from common.errors import RobotError
from common.schema.robot import RobotCommand, SafetyEnvelope
from services.sim_robot.controller import ControlTarget

MAX_TRANSLATIONAL_STIFFNESS = 5000.0  # N/m
MAX_ROTATIONAL_STIFFNESS = 300.0  # N·m/rad
_AXES = "xyz"


def clamp_workspace(
    position_m: np.ndarray, envelope: SafetyEnvelope
) -> tuple[np.ndarray, list[str]]:
    """Clamp a base-frame position into the workspace box; list each clamped coordinate."""
    lo = np.array(envelope.workspace_min_m)
    hi = np.array(envelope.workspace_max_m)
    out = np.clip(position_m, lo, hi)
    notes = []
    for i, axis in enumerate(_AXES):
        if position_m[i] > hi[i]:
            notes.append(f"workspace {axis} {position_m[i]:.3f} > {hi[i]:.3f} m")
        elif position_m[i] < lo[i]:
            notes.append(f"workspace {axis} {position_m[i]:.3f} < {lo[i]:.3f} m")
    return out, notes


def orthonormal_directions(directions: list, what: str = "force_directions") -> np.ndarray:
    """Rows of unit vectors, Gram–Schmidt orthonormalised; a degenerate set is an error."""
    rows: list[np.ndarray] = []
    for raw in directions:
        v = np.array(raw, dtype=float)
        for r in rows:
            v = v - (v @ r) * r
        norm = float(np.linalg.norm(v))
        if norm < 1e-6:
            raise RobotError(
                f"{what}: {list(raw)} is zero or parallel to an earlier direction",
                hint="give orthonormal unit vectors in the base frame",
            )
        rows.append(v / norm)
    return np.array(rows).reshape(len(rows), 3)


def command_target(
    command: RobotCommand, setpoint: SetpointFilter, duration_s: float
) -> tuple[ControlTarget, float, list[str]]:
    """Turn a command into the controller's target, the grip force (N) and violations.

    The commanded speeds are the set-point travel the command asks for in ``duration_s``.
    """
    env = command.envelope
    target_pos, notes = clamp_workspace(np.array(command.tcp_target.position), env)
    rotation = command.tcp_target.rotation()
    speed = float(np.linalg.norm(target_pos - setpoint.position_m)) / max(duration_s, 1e-9)
    if speed > env.max_speed_mps * 1.001:
        notes.append(f"speed {speed:.2f} > {env.max_speed_mps:.2f} m/s")
    turn = float(np.linalg.norm(pin.log3(rotation @ setpoint.rotation.T)))
    angular = turn / max(duration_s, 1e-9)
    if angular > env.max_angular_speed_radps * 1.001:
        notes.append(f"angular speed {angular:.2f} > {env.max_angular_speed_radps:.2f} rad/s")
    stiffness = np.array(command.stiffness, dtype=float)
    limits = np.array([MAX_TRANSLATIONAL_STIFFNESS] * 3 + [MAX_ROTATIONAL_STIFFNESS] * 3)
    for i, value in enumerate(stiffness):
        unit = "N/m" if i < 3 else "N·m/rad"
        if value > limits[i]:
            notes.append(f"stiffness[{i}] {value:.0f} > {limits[i]:.0f} {unit}")
        elif value < 0:
            notes.append(f"stiffness[{i}] {value:.0f} < 0 {unit}")
    stiffness = np.clip(stiffness, 0.0, limits)
    forces = np.array(command.force_n, dtype=float)
    for f in forces:
        if abs(f) > env.max_force_n:
            notes.append(f"force {abs(f):.1f} > {env.max_force_n:.1f} N")
    forces = np.clip(forces, -env.max_force_n, env.max_force_n)
    grip = command.gripper.force_n
    if grip > env.max_grip_force_n:
        notes.append(f"grip force {grip:.1f} > {env.max_grip_force_n:.1f} N")
        grip = env.max_grip_force_n
    target = ControlTarget(
        position_m=target_pos,
        rotation=rotation,
        stiffness=stiffness,
        force_directions=orthonormal_directions(command.force_directions),
        force_n=forces,
        max_force_n=env.max_force_n,
        max_speed_mps=env.max_speed_mps,
    )
    return target, grip, notes


class SetpointFilter:
    """Moves the controller's set-point toward the commanded target at bounded speed.

    Each physics step the position advances at most ``max_speed_mps · dt`` and the rotation
    at most ``max_angular_speed_radps · dt`` (about the base-frame axis that joins them).
    """

    def __init__(self, position_m: np.ndarray, rotation: np.ndarray) -> None:
        self.position_m = np.array(position_m, dtype=float)
        self.rotation = np.array(rotation, dtype=float)
        self.velocity_mps = np.zeros(3)
        self.angular_velocity_radps = np.zeros(3)

    def advance(
        self,
        goal_m: np.ndarray,
        goal_rotation: np.ndarray,
        max_speed: float,
        max_angular: float,
        dt_s: float,
    ) -> None:
        """One physics step toward (``goal_m``, ``goal_rotation``)."""
        delta = goal_m - self.position_m
        dist = float(np.sqrt(delta @ delta))
        step = max_speed * dt_s
        if dist > step:
            delta = delta * (step / dist)
        self.position_m = self.position_m + delta
        self.velocity_mps = delta / dt_s
        rotvec = pin.log3(goal_rotation @ self.rotation.T)
        angle = float(np.sqrt(rotvec @ rotvec))
        angular_step = max_angular * dt_s
        if angle > angular_step:
            rotvec = rotvec * (angular_step / angle)
        self.rotation = pin.exp3(rotvec) @ self.rotation
        self.angular_velocity_radps = rotvec / dt_s
