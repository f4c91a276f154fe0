"""Low-level Cartesian impedance / force controller, run in process at the physics rate.

Everything here is computed with pinocchio from joint positions/velocities and the wrist
F/T reading — never from simulator internals — so the same class would drive a real arm.

Control law (all vectors in the robot base frame, at the TCP)::

    F = P_m (K (p_r − p) − D_lin (v − v_r)) + Σ_i d_i (f_i + k_p ε_i + I_i) − d_f P_f v − gov(v)
    M = K_r log(R_r Rᵀ) − D_rot (ω − ω_r)
    τ = Jᵀ [F; M] + N (k_n (q_posture − q) − d_n q̇) + τ_limits + g(q)

* ``K`` = diag of the commanded stiffnesses along the base axes; ``P_m = I − P_f`` with
  ``P_f = Σ d_i d_iᵀ`` removes motion stiffness along the force-controlled directions ``d_i``.
* The controller tracks a reference ``(p_r, R_r)`` that follows the set-point through a
  first-order filter (``REFERENCE_TAU_S``), with ``(v_r, ω_r)`` its exact rate: the set-point
  moves at constant speed per command, so its velocity steps; a step in the damping
  reference would be an instant force of ~10 N at 5 cm/s (enough to lift a fingertip pressed
  on the table with 5 N off it). The filtered reference starts and stops smoothly, never
  moves faster than the set-point and lags it by ``REFERENCE_TAU_S`` × speed.
* Damping is near-critical per axis, ``2 sqrt(k Λ_ii)`` from the task-space inertia Λ.
* Force control along each ``d_i``: feed-forward ``f_i``, proportional feedback on the force
  error ``ε_i = f_i − f_measured,i`` and its integral ``I_i``. The integral runs only in
  contact (measured push above ``CONTACT_FRACTION`` of ``f_i``), integrates the error clipped
  to ``FORCE_INTEGRAL_ERROR_N`` and is bounded, so neither a free-space approach nor the
  spike of an impact winds it up; damping ``FORCE_DAMPING`` along ``d_i`` bounds the
  approach speed (free space: ``(1 + k_p) f / d_f``, 10 cm/s for 5 N).
* ``N = I − Jᵀ (J⁺)ᵀ`` (damped pseudo-inverse) carries the posture term; Λ and N are
  refreshed every ``INERTIA_EVERY`` ticks (they change slowly).

Sign convention of forces (the one every gta2 robot follows):
    ``wrench`` = the wrench the *environment exerts on the tool*, at the TCP, base frame,
    with the weight of gripper and mounted tool removed. A commanded force ``f`` along a
    direction ``d`` means the TCP pushes on the environment with ``f`` along ``d``; at
    equilibrium the measured wrench is ``−f d``. Pressing down on the table with 5 N
    (``d = (0, 0, −1)``, ``f = 5``) reads ``wrench[2] = +5`` N.

The tick runs ~10⁵ times per simulated minute, so it avoids per-tick allocation where numpy
allows: quantities that change once per command (projectors, damping) are cached per target.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from services.sim_robot.robot_model import RobotModel

GRAVITY = np.array([0.0, 0.0, -9.81])
FORCE_DAMPING = 200.0  # N·s/m along force-controlled directions
FORCE_P_GAIN = 3.0  # extra push per newton of force error
FORCE_INTEGRAL_GAIN = 10.0  # 1/s: integral of the force error (N) per second
FORCE_INTEGRAL_MIN_N = 2.0  # the integral is bounded by max(|f_i|, this)
FORCE_INTEGRAL_ERROR_N = 1.0  # force errors are clipped to ± this before they are integrated
CONTACT_FRACTION = 0.2  # measured push above this fraction of f_i counts as contact
REFERENCE_TAU_S = 0.03  # s: the first-order reference the controller tracks (docstring)
MIN_DAMPING = np.array([8.0, 8.0, 8.0, 0.4, 0.4, 0.4])
NULL_STIFFNESS = 4.0  # N·m/rad toward the posture
NULL_DAMPING = 0.8  # N·m·s/rad
LIMIT_MARGIN = 0.15  # rad from a joint limit where the barrier starts
LIMIT_STIFFNESS = 200.0  # N·m/rad
GOVERNOR_GAIN = 200.0  # N·s/m braking above the envelope's speed
INERTIA_EVERY = 10  # physics steps between updates of the task-space inertia
LIMIT_SLACK_RAD = 0.1  # beyond this from the barrier zone, skip it until the next check
_EYE3 = np.eye(3)
_EYE6 = np.eye(6)
_LOWER = np.tril_indices(6, -1)
_PINV_DAMPING = 1e-4 * np.eye(6)


def skew(v: np.ndarray) -> np.ndarray:
    """The matrix ``[v]×`` with ``[v]× u = v × u``."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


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
    """Limits one controller tick ran into: the clamped elastic force (N), the braked speed
    (m/s); 0 when not."""

    force_clamped_n: float = 0.0
    speed_governed_mps: float = 0.0


class _TargetTerms:
    """What the controller derives from one :class:`ControlTarget` (it changes per command).

    ``stiffness6`` multiplies the 6-D pose error; ``damping6`` (6×6, block diagonal
    ``P_m diag(D_lin) P_m`` and ``diag(D_rot)``) the 6-D velocity error.
    """

    def __init__(self, target: ControlTarget, lambda_diag: np.ndarray) -> None:
        dirs = np.asarray(target.force_directions, dtype=float).reshape(-1, 3)
        self.dirs = dirs
        self.forced = len(dirs) > 0
        self.projector_f = dirs.T @ dirs
        self.projector_m = _EYE3 - self.projector_f
        self.stiffness6 = np.asarray(target.stiffness, dtype=float).copy()
        self.damping6 = np.zeros((6, 6))
        self.refresh(lambda_diag)

    def refresh(self, lambda_diag: np.ndarray) -> None:
        """Near-critical damping for the current task-space inertia."""
        damping = np.maximum(2.0 * np.sqrt(self.stiffness6 * lambda_diag), MIN_DAMPING)
        pm = self.projector_m
        self.damping6[:3, :3] = pm @ (damping[:3, None] * pm)
        self.damping6[3:, 3:] = np.diag(damping[3:])


class CartesianController:
    """Cartesian impedance with force control, gravity compensation and a posture term."""

    def __init__(self, robot: RobotModel, dt_s: float, q_posture: np.ndarray) -> None:
        self.robot = robot
        self.dt_s = dt_s
        self.q_posture = np.array(q_posture, dtype=float)
        self._ref_alpha = dt_s / (REFERENCE_TAU_S + dt_s)
        self._lambda_diag = np.ones(6)
        self._limit_lo = robot.lower_limits + LIMIT_MARGIN
        self._limit_hi = robot.upper_limits - LIMIT_MARGIN
        self._error6 = np.zeros(6)
        self._error_linear = self._error6[:3]
        self._x18 = np.zeros(18)
        self._stack = np.zeros((6, 18))
        self._ref_step = np.zeros(3)
        self._weight = robot.tool_mass_kg * GRAVITY
        self._minus_weight = -self._weight
        self._ft_rotation = np.array(robot.ft_in_tcp_rotation)
        self._ft_at_tcp_axes = bool(np.allclose(self._ft_rotation, _EYE3, atol=1e-12))
        self._com_skew = skew(robot.tool_com_in_ft_m)
        self._tcp_skew = skew(robot.tcp_in_ft_m)
        self._posture_bias = np.zeros(6)
        self.report = ControlReport()
        self.reset()

    def reset(self) -> None:
        """Forget integrator and filter state (on reset)."""
        self._integral = np.zeros(0)
        self._integral_dirs = np.zeros((0, 3))
        self._ref_position: np.ndarray | None = None
        self._ref_rotation = np.eye(3)
        self._ref_velocity = np.zeros(6)
        self._ref_linear_velocity = self._ref_velocity[:3]
        self._ref_turning = True
        self._near_limit = True
        self._target: ControlTarget | None = None
        self._terms: _TargetTerms | None = None
        self._ticks = 0

    # --- measurement ------------------------------------------------------------------
    def external_force(self, ft_force: np.ndarray, tcp_rotation: np.ndarray) -> np.ndarray:
        """Environment force on the tool (N, base frame) from the sensor's force reading.

        The sensor reports the force the wrist exerts on the tool, in its own frame; the
        tool's weight is removed (static model).
        """
        rotation = tcp_rotation if self._ft_at_tcp_axes else tcp_rotation @ self._ft_rotation
        return self._minus_weight - rotation @ ft_force

    def external_wrench(
        self, ft_force: np.ndarray, ft_torque: np.ndarray, tcp: pin.SE3
    ) -> np.ndarray:
        """Environment wrench on the tool at the TCP (base frame) from the raw F/T reading."""
        rotation = tcp.rotation @ self._ft_rotation  # sensor frame in the base frame
        weight_s = rotation.T @ self._weight
        force_s = -np.asarray(ft_force) - weight_s
        # τ_s = −τ_ft − c × w, then moved to the TCP: τ_tcp = τ_s − t × f (sensor frame)
        torque_tcp_s = -np.asarray(ft_torque) - self._com_skew @ weight_s
        torque_tcp_s -= self._tcp_skew @ force_s
        return np.concatenate([rotation @ force_s, rotation @ torque_tcp_s])

    # --- the tick ---------------------------------------------------------------------
    def compute(
        self, q: np.ndarray, dq: np.ndarray, ft_force: np.ndarray, target: ControlTarget
    ) -> np.ndarray:
        """Joint torques (N·m) for one physics step; ``self.report`` says what was limited."""
        model, data, robot = self.robot.model, self.robot.data, self.robot
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacement(model, data, robot.tcp_frame)
        jac = pin.getFrameJacobian(model, data, robot.tcp_frame, pin.LOCAL_WORLD_ALIGNED)
        gravity = pin.computeGeneralizedGravity(model, data, q)
        tcp = data.oMf[robot.tcp_frame]
        rotation = tcp.rotation
        if self._ticks % INERTIA_EVERY == 0:
            self._update_inertia(q, jac)
        self._ticks += 1
        terms = self._terms_for(target)
        self._follow(target)
        error = self._error6
        np.subtract(self._ref_position, tcp.translation, out=self._error_linear)
        error[3:] = pin.log3(self._ref_rotation @ rotation.T)  # base-frame rotation vector
        twist = jac @ dq
        # x = [wrench; q; q̇] and tau = [Jᵀ | −N k_n | −N d_n] x + N k_n q_p + g(q)
        x, stack = self._x18, self._stack
        w = x[:6]
        np.multiply(terms.stiffness6, error, out=w)
        if terms.forced:
            w[:3] = terms.projector_m @ w[:3]
        self._clamp_elastic(w, target.max_force_n)
        w -= terms.damping6 @ (twist - self._ref_velocity)
        if terms.forced:
            w[:3] += self._force_control(twist[:3], rotation, ft_force, target, terms)
        self._govern(w, twist[:3], target.max_speed_mps)
        x[6:12] = q
        x[12:] = dq
        stack[:, :6] = jac.T
        tau = stack @ x
        tau += gravity
        tau += self._posture_bias
        if self._near_limit:
            tau += LIMIT_STIFFNESS * (
                np.maximum(self._limit_lo - q, 0.0) - np.maximum(q - self._limit_hi, 0.0)
            )
        return tau

    def _clamp_elastic(self, w: np.ndarray, max_force_n: float) -> None:
        """Bound the elastic force (translational part of ``w``) by ``max_force_n``."""
        f = w[:3]
        norm = math.sqrt(f @ f)
        report = self.report
        report.force_clamped_n = 0.0
        if norm > max_force_n:
            report.force_clamped_n = norm
            f *= max_force_n / norm

    def _govern(self, w: np.ndarray, velocity: np.ndarray, max_speed_mps: float) -> None:
        """Brake the TCP above the envelope's speed (translational part of ``w``)."""
        speed = math.sqrt(velocity @ velocity)
        report = self.report
        report.speed_governed_mps = 0.0
        if speed > max_speed_mps:
            report.speed_governed_mps = speed
            w[:3] -= GOVERNOR_GAIN * (speed - max_speed_mps) * velocity / speed

    def _follow(self, target: ControlTarget) -> None:
        """Advance the reference one tick toward the set-point (first-order filter)."""
        alpha, dt = self._ref_alpha, self.dt_s
        if self._ref_position is None:
            self._ref_position = np.array(target.position_m, dtype=float)
            self._ref_rotation = np.array(target.rotation, dtype=float)
        step = self._ref_step
        np.subtract(target.position_m, self._ref_position, out=step)
        step *= alpha
        self._ref_position += step
        np.multiply(step, 1.0 / dt, out=self._ref_linear_velocity)
        # the rotation settles in ~10 τ; skip the log/exp while neither moves
        rate = target.angular_velocity_radps
        if self._ref_turning or rate[0] or rate[1] or rate[2]:
            turn = alpha * pin.log3(target.rotation @ self._ref_rotation.T)
            self._ref_rotation = pin.exp3(turn) @ self._ref_rotation
            self._ref_velocity[3:] = turn / dt
            self._ref_turning = bool(turn @ turn > 1e-20)
            if not self._ref_turning:
                self._ref_velocity[3:] = 0.0

    def _terms_for(self, target: ControlTarget) -> _TargetTerms:
        if target is not self._target:
            self._target = target
            self._terms = _TargetTerms(target, self._lambda_diag)
        return self._terms

    def _force_control(
        self,
        velocity: np.ndarray,
        rotation: np.ndarray,
        ft_force: np.ndarray,
        target: ControlTarget,
        terms: _TargetTerms,
    ) -> np.ndarray:
        """Force along the force-controlled directions (N, base frame), damping included."""
        ext = self.external_force(ft_force, rotation)
        force = self._force_terms(terms.dirs, target, ext)
        force -= FORCE_DAMPING * (terms.projector_f @ velocity)
        return force

    def _force_terms(
        self, dirs: np.ndarray, target: ControlTarget, ext_force: np.ndarray
    ) -> np.ndarray:
        if self._integral_dirs.shape != dirs.shape or not np.array_equal(self._integral_dirs, dirs):
            self._integral = np.zeros(len(dirs))
            self._integral_dirs = dirs.copy()
        desired = target.force_n
        measured = -(dirs @ ext_force)  # push of the TCP on the environment along each d_i
        error = desired - measured
        bound = np.maximum(np.abs(desired), FORCE_INTEGRAL_MIN_N)
        in_contact = np.abs(measured) > CONTACT_FRACTION * np.abs(desired)
        # integrate small errors only: an impact's spike must not wind the integral down
        clipped = np.clip(error, -FORCE_INTEGRAL_ERROR_N, FORCE_INTEGRAL_ERROR_N)
        step = FORCE_INTEGRAL_GAIN * self.dt_s * clipped * in_contact
        self._integral = np.clip(self._integral + step, -bound, bound)
        limit = target.max_force_n
        magnitude = np.clip(desired + FORCE_P_GAIN * error + self._integral, -limit, limit)
        return dirs.T @ magnitude

    def _update_inertia(self, q: np.ndarray, jac: np.ndarray) -> None:
        model, data = self.robot.model, self.robot.data
        mass = pin.crba(model, data, q)  # upper triangle only
        mass[_LOWER] = mass.T[_LOWER]
        inv_lambda = jac @ np.linalg.solve(mass, jac.T)
        self._lambda_diag = np.diag(np.linalg.inv(inv_lambda + 1e-6 * _EYE6)).copy()
        # The posture projector changes as slowly as the inertia: refresh them together.
        pinv_t = np.linalg.solve(jac @ jac.T + _PINV_DAMPING, jac)
        null = _EYE6 - jac.T @ pinv_t
        self._stack[:, 6:12] = -NULL_STIFFNESS * null
        self._stack[:, 12:] = -NULL_DAMPING * null
        self._posture_bias = NULL_STIFFNESS * (null @ self.q_posture)
        if self._terms is not None:
            self._terms.refresh(self._lambda_diag)
        # joints cannot move LIMIT_SLACK_RAD in INERTIA_EVERY ticks: check the barrier here
        slack = LIMIT_SLACK_RAD
        self._near_limit = bool(
            (q < self._limit_lo + slack).any() or (q > self._limit_hi - slack).any()
        )
