"""The camera's renderer: MuJoCo's own Renderer's arrays bit for bit from two passes and one
GL context per robot; a still world rendered once per burst (the frames still differ by their
sensor noise), and again when the world moves."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from common.contracts.robot import ResetRequest
from services.sim_robot.camera import VISIBLE_GEOM_GROUPS, render_context_key
from services.sim_robot.robot_model import HOME_TCP_POSITION_M
from services.sim_robot.sim import SimRobot
from tests.services.sim_robot.conftest import move


@pytest.fixture(scope="module")
def robot():
    with SimRobot() as sim:
        yield sim


def test_a_burst_of_a_still_world_renders_once_and_draws_noise_per_frame(robot):
    robot.reset(ResetRequest(scene="ball_basket", seed=3, condition="realistic"))
    first, second = robot.observe(), robot.observe()
    assert robot._rendered is not None and not robot._rendered[1][0].flags.writeable
    assert not np.array_equal(first.depth_m, second.depth_m)  # each frame its own noise


def test_the_ideal_frames_of_a_still_world_are_equal_and_not_shared(robot):
    robot.reset(ResetRequest(scene="ball_basket", seed=3, condition="ideal"))
    first, second = robot.observe(), robot.observe()
    assert np.array_equal(first.rgb, second.rgb) and first.rgb is not second.rgb
    first.depth_m[0, 0] = -1.0  # an observation is the caller's to edit
    assert robot.observe().depth_m[0, 0] != -1.0


def test_the_world_moving_renders_again(robot):
    robot.reset(ResetRequest(scene="ball_basket", seed=3, condition="ideal"))
    before = robot.observe()
    move(robot, np.add(HOME_TCP_POSITION_M, (0.0, 0.0, 0.1)), seconds=0.5)
    after = robot.observe()
    assert not np.array_equal(before.rgb, after.rgb)


def _mujoco_renderer_arrays(robot: SimRobot):
    """RGB, depth buffer (m) and (object id, type) by mujoco.Renderer, pass by pass."""
    option = mujoco.MjvOption()
    option.sitegroup[:] = 0
    option.geomgroup[:] = 0
    for group in VISIBLE_GEOM_GROUPS:
        option.geomgroup[group] = 1
    camera = robot._camera.camera_id
    with mujoco.Renderer(robot.model, height=robot.height, width=robot.width) as renderer:
        renderer.update_scene(robot.data, camera, option)
        rgb = renderer.render().copy()
        renderer.enable_depth_rendering()
        renderer.update_scene(robot.data, camera, option)
        depth = renderer.render().copy()
        renderer.disable_depth_rendering()
        renderer.enable_segmentation_rendering()
        renderer.update_scene(robot.data, camera, option)
        objects = renderer.render().copy()
    return rgb, depth, objects, option


@pytest.mark.parametrize("condition", ["ideal", "realistic"])
def test_the_two_pass_render_is_mujocos_renderer_bit_for_bit(robot, condition):
    """After another scene was loaded into the same GL context (the context outlives resets)."""
    robot.reset(ResetRequest(scene="sweep", seed=2, condition=condition))
    robot.observe()
    robot.reset(ResetRequest(scene="fix_typo", seed=2, condition=condition))
    robot.observe()
    rgb, depth, objects, option = _mujoco_renderer_arrays(robot)
    ours = robot._camera.offscreen.render(robot.data, robot._camera.camera_id, option)
    for theirs, mine in zip((rgb, depth, objects), ours, strict=True):
        assert mine.dtype == theirs.dtype and np.array_equal(mine, theirs)


def test_a_render_context_is_kept_across_models_that_make_the_same_one(robot):
    """Worlds without meshes or textures that need the same context keep it; they still
    render as MuJoCo's Renderer does, and a world with textures gets a context of its own."""
    robot.reset(ResetRequest(scene="ball_basket", seed=4, condition="realistic"))
    robot.observe()
    offscreen = robot._camera.offscreen
    kept = offscreen._context
    for scene, seed in (("sweep", 5), ("close_drawer", 6), ("ball_basket", 7)):
        robot.reset(ResetRequest(scene=scene, seed=seed, condition="realistic"))
        robot.observe()
        assert render_context_key(robot.model) is not None
        assert offscreen._context is kept, scene
        rgb, depth, objects, option = _mujoco_renderer_arrays(robot)
        ours = offscreen.render(robot.data, robot._camera.camera_id, option)
        for theirs, mine in zip((rgb, depth, objects), ours, strict=True):
            assert np.array_equal(mine, theirs), scene
    robot.reset(ResetRequest(scene="fix_typo", seed=4, condition="realistic"))
    robot.observe()
    assert render_context_key(robot.model) is None  # the letters are textures
    assert offscreen._context is not kept
