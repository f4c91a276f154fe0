"""Scene physics the tasks depend on: a drawer that closes flush, a button that travels,
beads that stay in the box they land in, a cube that starts clear of the open drawer."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.robot import ResetRequest
from services.sim_robot.scenes import parts
from services.sim_robot.scenes.furniture import CAB_D, PLATE
from services.sim_robot.scenes.manipulation import BOX_FLOOR, BOX_H, BOX_HALF
from services.sim_robot.sim import SimRobot


def _push(robot: SimRobot, body: str, force_base: np.ndarray, seconds: float) -> None:
    """Apply a constant force (N, base frame) on a body's centre of mass for ``seconds``."""
    body_id = robot.model.body(body).id
    for _ in range(round(seconds / robot.model.opt.timestep)):
        robot.data.xfrc_applied[body_id, :3] = force_base
        robot._physics_step()
    robot.data.xfrc_applied[body_id, :3] = 0.0


@pytest.mark.parametrize("seed", [0, 1])
def test_a_drawer_pushed_shut_closes_flush_with_the_cabinet_front(seed):
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="close_drawer", seed=seed))
        assert robot.scene.drawer_opening_m > 0.09
        inward = -parts.body_rot(robot.data, "cabinet")[:, 0]  # the cabinet's front faces +x
        _push(robot, "drawer", 15.0 * inward, 1.5)  # well above the slide's 2 N friction
        assert robot.scene.drawer_opening_m < 0.001
        assert robot.evaluate().success
        # closed, the front's outer face is the cabinet's front plane
        front = robot.data.geom("drawer_front")
        local = parts.world_to_local(robot.data, "cabinet", front.xpos)
        assert local[0] + PLATE / 2 == pytest.approx(CAB_D / 2, abs=0.0015)
        # it sits in the opening: no contact with the cabinet's walls
        model = robot.model
        walls = {model.geom(f"cabinet_side{side:+d}").id for side in (-1, 1)}
        assert not parts.touching(robot.data, {model.geom("drawer_front").id}, walls)


def test_the_microwave_button_travels_when_pressed_and_springs_back():
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="microwave", seed=0))
        travel = robot.model.joint("button_slide").qposadr[0]
        into_the_front = -parts.body_rot(robot.data, "microwave")[:, 0]
        _push(robot, "start_button", 10.0 * into_the_front, 1.0)  # 500 N/m × 12 mm = 6 N
        assert robot.data.qpos[travel] > 0.011
        assert robot.evaluate().success
        _push(robot, "start_button", np.zeros(3), 1.0)
        assert robot.data.qpos[travel] < 0.001  # the spring returns it; the press stays latched
        assert robot.evaluate().success


def test_beads_falling_20cm_into_the_box_stay_in_it():
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="pour", seed=0))
        scene, data = robot.scene, robot.data
        rng = np.random.default_rng(0)
        for bead in scene.beads:  # a loose stream 20 cm above the rim, moving sideways
            local = [*rng.uniform(-0.03, 0.03, 2), BOX_H + 0.2 + rng.uniform(0, 0.05)]
            parts.teleport(robot.model, data, bead, parts.local_to_world(data, "box", local))
            joint = robot.model.body(bead).jntadr[0]
            dof = robot.model.jnt_dofadr[joint]
            data.qvel[dof : dof + 3] = [*rng.uniform(-0.1, 0.1, 2), 0.0]
        for _ in range(round(1.5 / robot.model.opt.timestep)):
            robot._physics_step()
        for bead in scene.beads:
            local = parts.world_to_local(data, "box", parts.body_pos(data, bead))
            assert parts.inside_box(local, BOX_HALF, (BOX_FLOOR, BOX_H)), f"{bead} at {local}"
            assert parts.body_speed(robot.model, data, bead) < 0.05
        assert scene.evaluate().metrics["beads_in_box_fraction"] == 1.0


@pytest.mark.parametrize("seed", [3, 4])
def test_the_cube_starts_on_the_table_clear_of_the_open_drawer(seed):
    with SimRobot() as robot:  # seeds 3 and 4 used to start the cube inside the drawer
        robot.reset(ResetRequest(scene="cube_drawer", seed=seed))
        scene = robot.scene
        cube = parts.body_pos(robot.data, "cube")
        assert cube[2] == pytest.approx(scene.cube_half, abs=0.001)
        drawer = parts.body_geoms(robot.model, "cabinet")
        assert not parts.touching(robot.data, drawer, parts.body_geoms(robot.model, "cube"))
