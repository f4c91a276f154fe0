"""Extents, support, height maps and pixel normals on rendered scenes (real MuJoCo).

Ground truth comes from the simulator and is read by the test only.
"""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.robot import ResetRequest
from common.lib.perception.burst import BURST_FRAMES, fuse_burst
from common.lib.perception.extents import (
    depth_noise_m,
    object_extents,
    outline,
    resting_on,
    visible_extents,
)
from common.lib.perception.heightmap import height_map
from common.lib.perception.masks import dilate
from common.lib.perception.pointcloud import SceneCloud, project
from services.grounding.objects import ObjectView
from services.grounding.parts import body_center
from services.sim_robot.sim import SimRobot

SCENES = [("ball_basket", 0), ("ball_basket", 2), ("cut", 0), ("phone_call", 4)]


@pytest.fixture(scope="module")
def views():
    out = {}
    with SimRobot() as robot:
        for scene, seed in SCENES:
            robot.reset(ResetRequest(scene=scene, seed=seed))
            out[scene if seed == 0 or scene == "phone_call" else f"{scene}/{seed}"] = (
                SceneCloud(robot.observe()),
                robot.scene,
            )
    return out


def test_heights_and_support(views):
    cloud, scene = views["ball_basket"]
    basket = object_extents(cloud, "basket")
    assert abs(basket.top_z - scene.basket_h) < 0.003
    assert abs(basket.support_z) < 0.002
    assert abs(basket.height_m - scene.basket_h) < 0.004
    assert abs(max(basket.size_xy) - 2 * (scene.basket_half + 0.008)) < 0.004
    ball = object_extents(cloud, "ball")
    assert abs(ball.top_z - 2 * scene.ball_r) < 0.002


def test_a_round_body_stands_on_its_support_and_its_centre_is_halfway_up(views):
    for key in ("ball_basket", "ball_basket/2"):
        cloud, scene = views[key]
        ball = object_extents(cloud, "ball")
        assert ball.bottom_z > ball.support_z + 0.01  # the lower part is hidden…
        assert abs(ball.underside_z) < 0.002  # …but the ball stands on the table
        assert abs(ball.mid_z - scene.ball_r) < 0.002
        assert ball.roundness > 0.7 and ball.center[2] == ball.mid_z


def test_support_is_the_surface_under_the_object(views):
    cloud, scene = views["cut"]
    dough = object_extents(cloud, "dough")
    assert abs(dough.support_z - 0.016) < 0.002  # the cutting board's top, not the table
    assert abs(dough.height_m - 2 * scene.dough_half[2]) < 0.003


def test_footprint_covers_what_an_object_on_top_hides(views):
    cloud, scene = views["phone_call"]
    centre = scene.data.body("phone_base").xpos[:2]
    assert resting_on(cloud, "phone base") == ["handset"]
    visible = visible_extents(cloud, "phone base")
    amodal = object_extents(cloud, "phone base")
    assert np.linalg.norm(visible.footprint_center - centre) > 0.02  # the handset hides half
    assert np.linalg.norm(amodal.footprint_center - centre) < 0.005
    assert amodal.hidden_by == ("handset",)
    handset = object_extents(cloud, "handset")
    assert handset.hidden_by == ()
    assert handset.length_m > 3 * handset.width_m  # a bar: pinched across
    assert handset.underside_z > handset.support_z  # held up by its cradle


def test_a_mask_spilt_onto_the_table_leaves_the_footprint_as_it_was():
    """A detector's mask dilated 3 px over the table beside a block takes table points lateral
    to the view: drawn from every point, the outline grows by more than a centimetre and its
    centre moves; the footprint (of the points standing above the support) does not."""
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="separate_objects", seed=3, condition="ideal"))
        observation = robot.observe()
        truth = robot.scene.data.body("toy_block").xpos[:2]
    ids = {label: sid for sid, label in observation.labels.items()}
    segmentation = observation.segmentation.copy()
    spill = dilate(segmentation == ids["toy block"], 3) & (segmentation == ids["table"])
    segmentation[spill] = ids["toy block"]
    spilt = SceneCloud(observation.model_copy(update={"segmentation": segmentation}))
    every_point = outline(spilt.object("toy block"))["footprint"]
    assert 2 * every_point.half.max() > 2 * 0.022 + 0.01
    assert np.linalg.norm(every_point.center - truth) > 0.003
    clean = object_extents(SceneCloud(observation), "toy block")
    block = object_extents(spilt, "toy block")
    np.testing.assert_allclose(block.size_xy, clean.size_xy, atol=0.002)
    assert np.linalg.norm(block.footprint_center - truth) < 0.002


def test_height_map_counts_each_cell_once():
    points = np.array([[0.001, 0.001, 0.0], [0.002, 0.003, 0.05], [0.012, 0.0, 0.02]])
    hmap = height_map(points, cell_m=0.005)
    assert len(hmap.cells) == 2
    np.testing.assert_allclose(sorted(hmap.top_z), [0.02, 0.05])
    np.testing.assert_allclose(hmap.point_top(), [0.05, 0.05, 0.02])


def test_pixel_normals_and_projection_round_trip(views):
    cloud, _ = views["cut"]
    board = cloud.object("cutting board")
    up = board.normals[np.isfinite(board.normals[:, 2])]
    assert np.median(up[:, 2]) > 0.999  # the board's top faces up
    pixels = project(cloud.observation, board.points[:50])
    np.testing.assert_allclose(pixels, board.pixels[:50], atol=1e-6)
    assert np.all(board.weights > 0)


def test_the_depth_noise_around_an_object_is_measured_from_the_image():
    """Noiseless depth reads as (almost) no noise, a D435-class frame as millimetres that grow
    with range; the ball's body centre, a sphere fitted within that noise, stays close."""
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="ball_basket", seed=5, condition="ideal"))
        assert depth_noise_m(SceneCloud(robot.observe()), "ball") < 2e-4
        robot.reset(ResetRequest(scene="ball_basket", seed=5, condition="realistic"))
        # the run-start view the pipeline grounds on: the camera's fused burst
        cloud = SceneCloud(fuse_burst([robot.observe() for _ in range(BURST_FRAMES)]))
        noise = depth_noise_m(cloud, "ball")
        assert 0.001 < noise < 0.008
        centre = body_center(ObjectView(cloud, "ball"))
        truth = robot.scene.ground_truth_keypoints()["ball_body_center"]
        assert "sphere fit" in centre.note
        assert np.linalg.norm(centre.position - truth) < 0.008
