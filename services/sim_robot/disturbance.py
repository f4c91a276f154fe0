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
from services.sim_robot.world import TABLE_BODY

log = logging.getLogger(__name__)

REACH_MIN_M = np.array([0.30, -0.40])
REACH_MAX_M = np.array([0.75, 0.40])
"""The table area (x, y in the base frame, m) a moved object's origin stays in."""
DIRECTIONS = 8
PENETRATION_M = 0.002
"""A moved object sinking this far into another one is in its way (m)."""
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
        self._supports = {0, model.body(TABLE_BODY).id}
        """Bodies an object may stand on: the world (floor) and the table."""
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

    def _shifts(self, origin: np.ndarray, tcp: np.ndarray) -> list[np.ndarray]:
        """Horizontal displacements of ``shift_m`` in the allowed directions, in seeded order
        (m); none when there is no shift."""
        size = self.perturbation.shift_m
        if size <= 0.0:
            return [np.zeros(3)]
        angles = self._rng.permutation(DIRECTIONS) * (2 * np.pi / DIRECTIONS)
        away = np.linalg.norm(origin[:2] - tcp[:2])
        found = []
        for angle in angles:
            step = size * np.array([np.cos(angle), np.sin(angle)])
            target = origin[:2] + step
            inside = bool(np.all(target >= REACH_MIN_M) and np.all(target <= REACH_MAX_M))
            if inside and np.linalg.norm(target - tcp[:2]) >= away - size / 2:
                found.append(np.array([*step, 0.0]))
        return found

    def _apply(self, tcp: np.ndarray) -> None:
        origin = self.data.xpos[self.body].copy()
        if self.perturbation.removed:
            self._move(REMOVED_SHIFT_M)
            self.moved_by_m = REMOVED_SHIFT_M
            return
        for shift in self._shifts(origin, tcp):
            self._move(shift)
            if not self._colliding():
                self.moved_by_m = shift
                return
            self._move(-shift, turn_deg=-self.perturbation.turn_deg)  # back: try the next
        self.moved_by_m = np.zeros(3)  # nowhere free to go: the object stays
        log.warning("perturbation %s: no free place to move to", self.perturbation.name)

    def _move(self, shift: np.ndarray, turn_deg: float | None = None) -> None:
        model, data = self.model, self.data
        turn = parts.yaw_quat(
            np.radians(self.perturbation.turn_deg if turn_deg is None else turn_deg)
        )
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

    def _colliding(self) -> bool:
        """Whether the moved object now sinks into anything but what it stands on."""
        mine = set(self._geoms.tolist())
        for contact in self.data.contact[: self.data.ncon]:
            pair = {int(contact.geom1), int(contact.geom2)}
            if len(pair & mine) != 1 or contact.dist > -PENETRATION_M:
                continue
            other = (pair - mine).pop()
            if self.model.geom_bodyid[other] not in self._supports:
                return True
        return False
