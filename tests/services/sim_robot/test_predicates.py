"""Every success predicate against near misses built directly in the MuJoCo world: a state
just short of success fails, the same state just past it succeeds (real MuJoCo, seed 0)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from common.contracts.robot import ResetRequest
from services.sim_robot.scenes import parts
from services.sim_robot.scenes.containers import CONTAINER_H, WALL
from services.sim_robot.scenes.furniture import TRAY_D
from services.sim_robot.scenes.manipulation import BOX_HALF, ROW_TOLERANCE_M, THREAD_PITCH_M
from services.sim_robot.scenes.sweep import DUSTPAN_HALF
from services.sim_robot.sim import SimRobot


@pytest.fixture
def sim():
    with SimRobot() as robot:
        yield robot


def _scene(sim: SimRobot, name: str, seed: int = 0):
    sim.reset(ResetRequest(scene=name, seed=seed))
    return sim.scene


def _on_table_beside(sim: SimRobot, body: str, frame: str, local_xy, half_height: float):
    """Teleport ``body`` to rest on the table at ``local_xy`` of ``frame``'s body."""
    point = parts.local_to_world(sim.data, frame, [*local_xy, 0.0])
    parts.teleport(sim.model, sim.data, body, [point[0], point[1], half_height + 0.0005])


def _set_speed(sim: SimRobot, body: str, speed_mps: float) -> None:
    dof = sim.model.jnt_dofadr[sim.model.body(body).jntadr[0]]
    sim.data.qvel[dof : dof + 3] = [speed_mps, 0.0, 0.0]


def test_ball_basket_near_misses(sim):
    scene = _scene(sim, "ball_basket")
    r, half = scene.ball_r, scene.basket_half
    _on_table_beside(sim, "ball", "basket", [half + WALL + r + 0.01, 0.0], r)  # 1 cm outside
    assert not sim.evaluate().success
    inside = [half - r - 0.003, 0.0, WALL + r + 0.001]
    parts.teleport(sim.model, sim.data, "ball", parts.local_to_world(sim.data, "basket", inside))
    assert sim.evaluate().success  # at the inner wall, on the floor
    _set_speed(sim, "ball", 0.08)
    assert not sim.evaluate().success  # still rolling
    above = [0.0, 0.0, scene.basket_h + r + 0.01]
    parts.teleport(sim.model, sim.data, "ball", parts.local_to_world(sim.data, "basket", above))
    assert not sim.evaluate().success  # 1 cm above the volume


def test_ball_basket_obstacle_fails_once_the_wall_was_touched(sim):
    scene = _scene(sim, "ball_basket_obstacle")
    scene.script_success()
    assert sim.evaluate().success
    scene.wall_touched = True
    assert not sim.evaluate().success


def test_cube_drawer_near_miss_one_cm_in_front_of_the_tray(sim):
    scene = _scene(sim, "cube_drawer")
    h = scene.cube_half
    _on_table_beside(sim, "cube", "drawer", [TRAY_D / 2 + h + 0.01, 0.0], h)
    assert not sim.evaluate().success
    scene.script_success()
    assert sim.evaluate().success


@pytest.mark.parametrize(("opening_m", "success"), [(0.015, False), (0.005, True)])
def test_close_drawer_near_miss_at_one_and_a_half_cm(sim, opening_m, success):
    scene = _scene(sim, "close_drawer")
    sim.data.qpos[scene._qadr] = opening_m
    mujoco.mj_forward(sim.model, sim.data)
    assert sim.evaluate().success is success


@pytest.mark.parametrize(("travel_m", "success"), [(0.004, False), (0.007, True)])
def test_microwave_button_near_miss_pressed_4mm(sim, travel_m, success):
    scene = _scene(sim, "microwave")
    sim.data.qpos[scene._qadr] = travel_m
    mujoco.mj_forward(sim.model, sim.data)
    scene.monitor()
    assert sim.evaluate().success is success


@pytest.mark.parametrize(
    ("scene_name", "short", "enough"),
    [("iron_tie", 0.7, 0.85), ("erase_scribble", 0.85, 0.92), ("cut", 0.75, 0.85)],
)
def test_strip_tasks_near_miss_on_the_covered_fraction(sim, scene_name, short, enough):
    scene = _scene(sim, scene_name)
    for fraction, success in ((short, False), (enough, True)):
        count = len(scene.marked)
        scene.marked[:] = False
        scene.marked[: int(np.ceil(fraction * count))] = True
        assert sim.evaluate().success is success, f"{scene_name} at {fraction:.0%}"


def test_phone_call_near_miss_lifted_9cm(sim):
    scene = _scene(sim, "phone_call")
    base = parts.body_pos(sim.data, "handset")
    for lift, success in ((0.09, False), (0.11, True)):
        parts.teleport(sim.model, sim.data, "handset", base + np.array([0.0, 0.0, lift]))
        assert sim.evaluate().success is success, lift
    assert scene.rest_z == pytest.approx(base[2])


def test_pour_near_miss_with_75_percent_of_the_beads(sim):
    scene = _scene(sim, "pour")
    scene.script_success()
    outside = round(0.25 * len(scene.beads))
    for i, bead in enumerate(scene.beads[:outside]):
        _on_table_beside(sim, bead, "box", [BOX_HALF[0] + 0.05, -0.05 + 0.025 * i], 0.006)
    assert not sim.evaluate().success
    assert sim.evaluate().metrics["beads_in_box_fraction"] == pytest.approx(0.75)


def test_unscrew_nut_near_miss_at_1_9_turns(sim):
    scene = _scene(sim, "unscrew_nut")
    for turns, success in ((1.9, False), (2.0, True)):
        sim.data.qpos[scene._turn] = 2 * np.pi * turns
        sim.data.qpos[sim.model.joint("nut_rise").qposadr[0]] = turns * THREAD_PITCH_M
        mujoco.mj_forward(sim.model, sim.data)
        assert sim.evaluate().success is success, turns


def test_fix_typo_near_miss_one_block_4cm_off_the_row(sim):
    scene = _scene(sim, "fix_typo")
    scene.script_success()
    assert sim.evaluate().success
    block = f"letter_block_{scene.word[0].lower()}"
    p = parts.body_pos(sim.data, block)
    parts.teleport(sim.model, sim.data, block, [scene.row_x + ROW_TOLERANCE_M + 0.005, p[1], p[2]])
    assert not sim.evaluate().success


def test_sweep_near_miss_one_piece_1cm_outside_the_dustpan(sim):
    scene = _scene(sim, "sweep")
    scene.script_success()
    assert sim.evaluate().success
    piece = parts.body_pos(sim.data, "trash_1")
    local = parts.world_to_local(sim.data, "dustpan", piece)
    target = parts.local_to_world(sim.data, "dustpan", [DUSTPAN_HALF[0] + 0.01, local[1], local[2]])
    parts.teleport(sim.model, sim.data, "trash_1", target)
    assert not sim.evaluate().success


def test_separate_objects_requires_inside_released_and_at_rest(sim):
    scene = _scene(sim, "separate_objects")
    scene.script_success()
    assert sim.evaluate().success
    fruit = next(label for label, is_fruit in scene.items if is_fruit).replace(" ", "_")
    other = next(label for label, is_fruit in scene.items if not is_fruit).replace(" ", "_")
    _set_speed(sim, fruit, 0.08)
    assert not sim.evaluate().success  # a fruit still moving
    scene.script_success()
    held = parts.local_to_world(sim.data, "pink_container", [0.0, 0.0, CONTAINER_H + 0.03])
    parts.teleport(sim.model, sim.data, other, held)
    assert not sim.evaluate().success  # held 3 cm above the rim: not in the volume
    scene.script_success()
    _on_table_beside(sim, fruit, "white_bowl", [0.085 + 0.006 + 0.045, 0.0], 0.035)
    assert not sim.evaluate().success  # 1 cm outside the bowl
    scene.script_success()
    assert sim.evaluate().success
