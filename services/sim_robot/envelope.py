"""The safety envelope, enforced on every command: clamp, never refuse, and say what was hit.

* the TCP target is clamped into the workspace box;
* the set-point moves toward the target no faster than the envelope's linear and angular
  speeds (a command that asks for more is reported as a speed violation);
* desired forces are clamped to ``max_force_n``, the grip force to ``max_grip_force_n``;
* stiffnesses are clamped to what the controller can render stably at the physics rate.

Violations are short strings such as ``"speed 0.90 > 0.50 m/s"``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from common.contracts.errors import RobotError
from common.contracts.robot import RobotCommand, SafetyEnvelope
from services.sim_robot.controller import ControlTarget

MAX_TRANSLATIONAL_STIFFNESS = 5000.0  # N/m
MAX_ROTATIONAL_STIFFNESS = 300.0  # N·m/rad
_AXES = "xyz"
_STIFFNESS_LIMITS = np.array([MAX_TRANSLATIONAL_STIFFNESS] * 3 + [MAX_ROTATIONAL_STIFFNESS] * 3)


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


@dataclass(frozen=True)
class Travel:
    """How far a command moves the set-point: distance (m) and rotation vector (rad, base
    frame) from the set-point to the commanded target."""

    dist_m: float
    rotvec: np.ndarray

    @property
    def turn_rad(self) -> float:
        """Angle of the rotation (rad)."""
        return float(np.sqrt(self.rotvec @ self.rotvec))


def command_target(
    command: RobotCommand, setpoint: SetpointFilter, duration_s: float
) -> tuple[ControlTarget, float, list[str], Travel]:
    """Turn a command into the controller's target, the grip force (N), violations and the
    set-point's travel toward the target.

    The commanded speeds are the set-point travel the command asks for in ``duration_s``.
    """
    env = command.envelope
    target_pos, notes = clamp_workspace(np.array(command.tcp_target.position), env)
    rotation = command.tcp_target.rotation()
    delta = target_pos - setpoint.position_m
    travel = Travel(float(np.sqrt(delta @ delta)), pin.log3(rotation @ setpoint.rotation.T))
    speed = travel.dist_m / max(duration_s, 1e-9)
    if speed > env.max_speed_mps * 1.001:
        notes.append(f"speed {speed:.2f} > {env.max_speed_mps:.2f} m/s")
    angular = travel.turn_rad / max(duration_s, 1e-9)
    if angular > env.max_angular_speed_radps * 1.001:
        notes.append(f"angular speed {angular:.2f} > {env.max_angular_speed_radps:.2f} rad/s")
    stiffness = np.array(command.stiffness, dtype=float)
    if (stiffness > _STIFFNESS_LIMITS).any() or (stiffness < 0.0).any():
        notes.extend(_stiffness_notes(stiffness))
        stiffness = np.clip(stiffness, 0.0, _STIFFNESS_LIMITS)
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
    return target, grip, notes, travel


def _stiffness_notes(stiffness: np.ndarray) -> list[str]:
    notes = []
    for i, value in enumerate(stiffness):
        unit = "N/m" if i < 3 else "N·m/rad"
        if value > _STIFFNESS_LIMITS[i]:
            notes.append(f"stiffness[{i}] {value:.0f} > {_STIFFNESS_LIMITS[i]:.0f} {unit}")
        elif value < 0:
            notes.append(f"stiffness[{i}] {value:.0f} < 0 {unit}")
    return notes


class SetpointFilter:
    """Moves the controller's set-point toward the commanded target at bounded speed.

    Each physics step the position advances at most ``max_speed_mps · dt`` and the rotation
    at most ``max_angular_speed_radps · dt`` (about the base-frame axis that joins them).
    :meth:`plan` takes a new goal (once per command); :meth:`advance` makes one physics step.
    The set-point's arrays are updated in place (the controller's target refers to them).
    """

    def __init__(self, position_m: np.ndarray, rotation: np.ndarray) -> None:
        self.position_m = np.array(position_m, dtype=float)
        self.rotation = np.array(rotation, dtype=float)
        self.velocity_mps = np.zeros(3)
        self.angular_velocity_radps = np.zeros(3)
        self._goal_m = self.position_m.copy()
        self._goal_rotation = self.rotation.copy()
        self._dt_s = 1.0
        self._linear = (0.0, 0.0, np.zeros(3))  # (remaining m, step m, increment per step)
        self._angular = (0.0, 0.0, np.eye(3))  # (remaining rad, step rad, rotation per step)

    def plan(
        self,
        goal_m: np.ndarray,
        goal_rotation: np.ndarray,
        max_speed: float,
        max_angular: float,
        dt_s: float,
        *,
        rotvec: np.ndarray | None = None,
    ) -> None:
        """Head for (``goal_m``, ``goal_rotation``) at ``max_speed`` (m/s), ``max_angular``
        (rad/s), in physics steps of ``dt_s``; ``rotvec`` is ``log(R_goal Rᵀ)`` if known."""
        self._dt_s = dt_s
        self._goal_m = np.array(goal_m, dtype=float)
        self._goal_rotation = np.array(goal_rotation, dtype=float)
        delta = self._goal_m - self.position_m
        dist = float(np.sqrt(delta @ delta))
        step = max_speed * dt_s
        increment = delta * (step / dist) if dist > 0.0 else np.zeros(3)
        self._linear = (dist, step, increment)
        if rotvec is None:
            rotvec = pin.log3(self._goal_rotation @ self.rotation.T)
        angle = float(np.sqrt(rotvec @ rotvec))
        angular_step = max_angular * dt_s
        turn = pin.exp3(rotvec * (angular_step / angle)) if angle > angular_step else np.eye(3)
        self._angular = (angle, angular_step, turn)
        self._angular_rate = rotvec * (max_angular / angle) if angle > 0.0 else np.zeros(3)

    def advance(self) -> None:
        """One physics step toward the planned goal."""
        remaining, step, increment = self._linear
        if remaining > step:
            self.position_m += increment
            self.velocity_mps[:] = increment / self._dt_s
            self._linear = (remaining - step, step, increment)
        elif remaining > 0.0:
            self.velocity_mps[:] = (self._goal_m - self.position_m) / self._dt_s
            self.position_m[:] = self._goal_m
            self._linear = (0.0, step, increment)
        elif remaining == 0.0:  # arrived one step ago: now at rest
            self.velocity_mps[:] = 0.0
            self._linear = (-1.0, step, increment)
        remaining, step, turn = self._angular
        if remaining > step:
            self.rotation[:] = turn @ self.rotation
            self.angular_velocity_radps[:] = self._angular_rate
            self._angular = (remaining - step, step, turn)
        elif remaining > 0.0:
            self.angular_velocity_radps[:] = (
                pin.log3(self._goal_rotation @ self.rotation.T) / self._dt_s
            )
            self.rotation[:] = self._goal_rotation
            self._angular = (0.0, step, turn)
        elif remaining == 0.0:  # arrived one step ago: now at rest
            self.angular_velocity_radps[:] = 0.0
            self._angular = (-1.0, step, turn)
