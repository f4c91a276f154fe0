"""Apply one scripted perturbation (:mod:`common.contracts.perturbations`) during an episode.

A :class:`Disturber` watches the robot state after every lockstep step and, the first time
its trigger fires, moves its object: a free body through its joint (and at rest), a fixed
one (a basket, a cabinet with its drawer, a whiteboard with its scribble) through its pose
in the model, so that everything attached to it moves along. The direction is drawn from the
episode's seed among eight horizontal ones, keeping the object's origin inside
:data:`REACH_MIN_M`..:data:`REACH_MAX_M` and not bringing it toward the gripper; a removed object is
taken out of the cell. The robot is never told: only a new observation shows it.
"""

from __future__ import annotations

import logging
import zlib

import mujoco
import numpy as np

from common.contracts.perturbations import Perturbation
from common.contracts.robot import RobotState
from services.sim_robot.scenes import parts

log = logging.getLogger(__name__)

REACH_MIN_M = np.array([0.30, -0.40])
REACH_MAX_M = np.array([0.75, 0.40])
"""The table area (x, y in the base frame, m) a moved object's origin stays in."""
DIRECTIONS = 8
REMOVED_SHIFT_M = np.array([0.0, 0.0, -5.0])
"""Where a removed object goes: below the floor, out of every camera's view and reach."""


class Disturber:
    """One perturbation of one episode (see the module docstring)."""

    def __init__(
        self, perturbation: Perturbation, model: mujoco.MjModel, data: mujoco.MjData, seed: int
    ) -> None:
        self.perturbation = perturbation
        self.model, self.data = model, data
        self.body = model.body(perturbation.body).id
        self._geoms = np.array(sorted(parts.body_geoms(model, perturbation.body)), dtype=int)
        self._rng = np.random.default_rng([seed, zlib.crc32(perturbation.name.encode())])
        self._was_holding: bool | None = None
        self.applied_at_s: float | None = None
        self.moved_by_m: np.ndarray | None = None

    @property
    def done(self) -> bool:
        """True once the perturbation was applied."""
        return self.applied_at_s is not None

    def after_step(self, state: RobotState) -> bool:
        """Apply the perturbation if its trigger fires now (once); True when it did."""
        if self.done:
            return False
        fired = self._fired(state)
        self._was_holding = state.holding
        if not fired:
            return False
        self._apply(np.array(state.tcp_pose.position, dtype=float))
        self.applied_at_s = state.time_s
        log.info(
            "perturbation %s at %.2f s: %s moved by %s m, turned %.0f°",
            self.perturbation.name,
            state.time_s,
            self.perturbation.body,
            np.round(self.moved_by_m, 3).tolist() if self.moved_by_m is not None else None,
            self.perturbation.turn_deg,
        )
        return True

    def _fired(self, state: RobotState) -> bool:
        if self.perturbation.trigger == "grasp":
            # a rising edge: a tool held from the start is no grasp
            return state.holding and self._was_holding is False
        tcp = np.array(state.tcp_pose.position, dtype=float)
        centres = self.data.geom_xpos[self._geoms]
        reach = np.linalg.norm(centres - tcp, axis=1) - self.model.geom_rbound[self._geoms]
        return bool(np.min(reach) <= self.perturbation.near_m)

    def _shift(self, origin: np.ndarray, tcp: np.ndarray) -> np.ndarray:
        """A horizontal displacement of ``shift_m`` in a seeded allowed direction (m)."""
        size = self.perturbation.shift_m
        if size <= 0.0:
            return np.zeros(3)
        angles = self._rng.permutation(DIRECTIONS) * (2 * np.pi / DIRECTIONS)
        away = np.linalg.norm(origin[:2] - tcp[:2])
        for angle in angles:
            step = size * np.array([np.cos(angle), np.sin(angle)])
            target = origin[:2] + step
            inside = bool(np.all(target >= REACH_MIN_M) and np.all(target <= REACH_MAX_M))
            if inside and np.linalg.norm(target - tcp[:2]) >= away - size / 2:
                return np.array([*step, 0.0])
        return np.zeros(3)  # nowhere to go: the object stays (the log says so)

    def _apply(self, tcp: np.ndarray) -> None:
        model, data = self.model, self.data
        origin = data.xpos[self.body].copy()
        shift = REMOVED_SHIFT_M if self.perturbation.removed else self._shift(origin, tcp)
        turn = parts.yaw_quat(np.radians(self.perturbation.turn_deg))
        if model.body_jntnum[self.body] > 0:
            joint = model.body_jntadr[self.body]
            adr, dof = model.jnt_qposadr[joint], model.jnt_dofadr[joint]
            data.qpos[adr : adr + 3] += shift
            data.qpos[adr + 3 : adr + 7] = parts.quat_mul(turn, list(data.qpos[adr + 3 : adr + 7]))
            data.qvel[dof : dof + 6] = 0.0
        else:
            model.body_pos[self.body] += shift
            model.body_quat[self.body] = parts.quat_mul(turn, list(model.body_quat[self.body]))
        mujoco.mj_forward(model, data)
        self.moved_by_m = shift
