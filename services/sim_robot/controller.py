"""Low-level Cartesian impedance / force controller, run in process at the physics rate.

Everything here is computed with pinocchio from joint positions/velocities and the wrist
F/T reading — never from simulator internals — so the same class would drive a real arm.

Control law (all vectors in the robot base frame, at the TCP)::

    F = P_m (K e_p + D_lin (v_d − v)) + Σ_i d_i (f_i + I_i) − governor(v)   (translational)
    M = K_r e_r + D_rot (ω_d − ω)                                           (rotational)
    τ = Jᵀ [F; M] + N (k_n (q_posture − q) − d_n q̇) + τ_limits + g(q)

* ``K`` = diag of the commanded stiffnesses along the base axes; ``P_m = I − Σ d_i d_iᵀ``
  removes motion stiffness along the force-controlled directions ``d_i``.
* Damping is near-critical per axis: ``2 sqrt(k Λ_ii)`` from the task-space inertia Λ.
* Force control: feed-forward ``f_i`` plus an integral of the force error; damping
  ``FORCE_DAMPING`` along ``d_i`` bounds the approach speed in free space.
* ``N = I − Jᵀ (J⁺)ᵀ`` (damped pseudo-inverse) carries the posture term; Λ and N are
  refreshed every ``INERTIA_EVERY`` ticks (they change slowly; this halves the tick cost).

Sign convention of forces (the one every gta2 robot follows):
    ``wrench`` = the wrench the *environment exerts on the tool*, at the TCP, base frame,
    with the weight of gripper and mounted tool removed. A commanded force ``f`` along a
    direction ``d`` means the TCP pushes on the environment with ``f`` along ``d``; at
    equilibrium the measured wrench is ``−f d``. Pressing down on the table with 5 N
    (``d = (0, 0, −1)``, ``f = 5``) reads ``wrench[2] = +5`` N.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from services.sim_robot.robot_model import RobotModel

GRAVITY = np.array([0.0, 0.0, -9.81])
FORCE_DAMPING = 60.0  # N·s/m along force-controlled directions: 5 N → ≤ 8 cm/s approach
FORCE_INTEGRAL_GAIN = 4.0  # 1/s: integral of the force error (N) per second
MIN_DAMPING = np.array([8.0, 8.0, 8.0, 0.4, 0.4, 0.4])
NULL_STIFFNESS = 4.0  # N·m/rad toward the posture
NULL_DAMPING = 0.8  # N·m·s/rad
LIMIT_MARGIN = 0.15  # rad from a joint limit where the barrier starts
LIMIT_STIFFNESS = 200.0  # N·m/rad
INERTIA_EVERY = 10  # physics steps between updates of the task-space inertia
_EYE3 = np.eye(3)
_EYE6 = np.eye(6)
_PINV_DAMPING = 1e-4 * np.eye(6)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """3-vector cross product (np.cross costs ~25 µs a call; this runs every tick)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


@dataclass
class ControlTarget:
    """The effective command the controller tracks (already clamped by the envelope).

    ``position_m``/``rotation``: TCP set-point in the base frame; ``stiffness``: 6 values
    (N/m, N·m/rad) along base axes; ``force_directions``: (k, 3) orthonormal rows;
    ``force_n``: (k,) desired push along each; ``max_force_n``/``max_speed_mps``: limits;
    ``velocity_mps``/``angular_velocity_radps``: the set-point's own motion (damping acts on
    the velocity error, so a moving set-point is followed without lag).
    """

    position_m: np.ndarray
    rotation: np.ndarray
    stiffness: np.ndarray
    force_directions: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    force_n: np.ndarray = field(default_factory=lambda: np.zeros(0))
    max_force_n: float = 30.0
    max_speed_mps: float = 0.5
    velocity_mps: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angular_velocity_radps: np.ndarray = field(default_factory=lambda: np.zeros(3))


@dataclass
class ControlReport:
    """What one controller tick measured (base frame): TCP pose/twist and external wrench."""

    tcp: pin.SE3
    twist: np.ndarray
    wrench: np.ndarray
    force_clamped_n: float = 0.0
    speed_governed_mps: float = 0.0


class CartesianController:
    """Cartesian impedance with force control, gravity compensation and a posture term."""

    def __init__(self, robot: RobotModel, dt_s: float, q_posture: np.ndarray) -> None:
        self.robot = robot
        self.dt_s = dt_s
        self.q_posture = np.array(q_posture, dtype=float)
        self._integral = np.zeros(0)
        self._integral_dirs = np.zeros((0, 3))
        self._lambda_diag = np.ones(6)
        self._null = np.zeros((6, 6))
        self._ticks = 0

    def reset(self) -> None:
        """Forget integrator state (on reset and whenever the force subspace changes)."""
        self._integral = np.zeros(0)
        self._integral_dirs = np.zeros((0, 3))
        self._ticks = 0

    def external_wrench(
        self, ft_force: np.ndarray, ft_torque: np.ndarray, tcp: pin.SE3
    ) -> np.ndarray:
        """Environment wrench on the tool at the TCP (base frame) from the raw F/T reading.

        ``ft_force``/``ft_torque`` are what the sensor reports in its own frame: the force and
        torque the wrist exerts on the tool. The tool's weight is removed (static model).
        """
        data, robot = self.robot.data, self.robot
        flange = data.oMi[robot.flange_joint]
        sensor = flange * robot.ft_in_flange
        rot = sensor.rotation
        wrist_force = rot @ ft_force
        wrist_torque = rot @ ft_torque
        weight = robot.tool_mass_kg * GRAVITY
        com = flange.act(robot.tool_com_flange_m)
        force = -wrist_force - weight
        torque_sensor = -wrist_torque - cross(com - sensor.translation, weight)
        torque_tcp = torque_sensor + cross(sensor.translation - tcp.translation, force)
        return np.concatenate([force, torque_tcp])

    def compute(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        ft_force: np.ndarray,
        ft_torque: np.ndarray,
        target: ControlTarget,
    ) -> tuple[np.ndarray, ControlReport]:
        """Joint torques (N·m) for one physics step, and what was measured."""
        model, data, robot = self.robot.model, self.robot.data, self.robot
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacement(model, data, robot.tcp_frame)
        jac = pin.getFrameJacobian(model, data, robot.tcp_frame, pin.LOCAL_WORLD_ALIGNED)
        gravity = pin.computeGeneralizedGravity(model, data, q)
        tcp = data.oMf[robot.tcp_frame]
        twist = jac @ dq
        wrench = self.external_wrench(ft_force, ft_torque, tcp)
        if self._ticks % INERTIA_EVERY == 0:
            self._update_inertia(q, jac)
        self._ticks += 1

        force, clamped, governed = self._translational(tcp, twist[:3], wrench[:3], target)
        moment = self._rotational(tcp, twist[3:], target)
        tau = jac.T @ np.concatenate([force, moment])
        tau += self._posture(q, dq) + gravity
        report = ControlReport(tcp.copy(), twist, wrench, clamped, governed)
        return tau, report

    def _translational(
        self, tcp: pin.SE3, velocity: np.ndarray, ext_force: np.ndarray, target: ControlTarget
    ) -> tuple[np.ndarray, float, float]:
        dirs = target.force_directions
        projector_f = dirs.T @ dirs
        projector_m = _EYE3 - projector_f
        k = target.stiffness[:3]
        damping = np.maximum(2.0 * np.sqrt(k * self._lambda_diag[:3]), MIN_DAMPING[:3])
        elastic = projector_m @ (k * (target.position_m - tcp.translation))
        clamped = 0.0
        norm = float(np.linalg.norm(elastic))
        if norm > target.max_force_n:
            clamped = norm
            elastic *= target.max_force_n / norm
        damp = projector_m @ (damping * (projector_m @ (velocity - target.velocity_mps)))
        force = elastic - damp - FORCE_DAMPING * (projector_f @ velocity)
        if len(dirs):
            force += self._force_terms(dirs, target, ext_force)
        speed = float(np.linalg.norm(velocity))
        governed = 0.0
        if speed > target.max_speed_mps:
            governed = speed
            force -= 200.0 * (speed - target.max_speed_mps) * velocity / speed
        return force, clamped, governed

    def _force_terms(
        self, dirs: np.ndarray, target: ControlTarget, ext_force: np.ndarray
    ) -> np.ndarray:
        if self._integral_dirs.shape != dirs.shape or not np.allclose(self._integral_dirs, dirs):
            self._integral = np.zeros(len(dirs))
            self._integral_dirs = dirs.copy()
        measured = -(dirs @ ext_force)  # push of the TCP on the environment along each d_i
        error = target.force_n - measured
        limit = target.max_force_n
        self._integral = np.clip(
            self._integral + FORCE_INTEGRAL_GAIN * error * self.dt_s, -limit, limit
        )
        magnitude = np.clip(target.force_n + self._integral, -limit, limit)
        return dirs.T @ magnitude

    def _rotational(self, tcp: pin.SE3, omega: np.ndarray, target: ControlTarget) -> np.ndarray:
        k = target.stiffness[3:]
        error = pin.log3(target.rotation @ tcp.rotation.T)  # base-frame rotation vector
        damping = np.maximum(2.0 * np.sqrt(k * self._lambda_diag[3:]), MIN_DAMPING[3:])
        return k * error - damping * (omega - target.angular_velocity_radps)

    def _posture(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        tau0 = NULL_STIFFNESS * (self.q_posture - q) - NULL_DAMPING * dq
        lower = self.robot.lower_limits + LIMIT_MARGIN
        upper = self.robot.upper_limits - LIMIT_MARGIN
        barrier = LIMIT_STIFFNESS * (np.maximum(lower - q, 0.0) - np.maximum(q - upper, 0.0))
        return self._null @ tau0 + barrier

    def _update_inertia(self, q: np.ndarray, jac: np.ndarray) -> None:
        model, data = self.robot.model, self.robot.data
        mass = pin.crba(model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        inv_lambda = jac @ np.linalg.solve(mass, jac.T)
        self._lambda_diag = np.diag(np.linalg.inv(inv_lambda + 1e-6 * _EYE6)).copy()
        # The posture projector changes as slowly as the inertia: refresh them together.
        pinv_t = np.linalg.solve(jac @ jac.T + _PINV_DAMPING, jac)
        self._null = _EYE6 - jac.T @ pinv_t
