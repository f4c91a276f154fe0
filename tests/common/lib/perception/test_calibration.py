"""The camera pose levelled to the work table (real MuJoCo renders, both sensing conditions)."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.robot import ResetRequest
from common.lib.geometry import arrays_to_pose, pose_to_arrays, rotation_about
from common.lib.perception.burst import BURST_FRAMES, fuse_burst
from common.lib.perception.calibration import level_to_table
from common.lib.perception.pointcloud import backproject, pixel_rays
from services.sim_robot.sim import SimRobot


def table_fit(observation) -> tuple[float, float]:
    """(height at the workspace's middle (m), tilt (deg)) of a least-squares plane through
    the table's points near its top."""
    ids = [i for i, name in observation.labels.items() if name == "table"]
    points = backproject(observation)
    table = points[np.isin(observation.segmentation, ids) & np.isfinite(points[..., 2])]
    table = table[np.abs(table[:, 2]) < 0.03]
    design = np.column_stack([table[:, 0], table[:, 1], np.ones(len(table))])
    (a, b, c), *_ = np.linalg.lstsq(design, table[:, 2], rcond=None)
    return float(a * 0.5 + c), float(np.degrees(np.arctan(np.hypot(a, b))))


@pytest.fixture(scope="module")
def views():
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="separate_objects", seed=17000, condition="realistic"))
        realistic = fuse_burst([robot.observe() for _ in range(BURST_FRAMES)])
        robot.reset(ResetRequest(scene="separate_objects", seed=17000, condition="ideal"))
        ideal = robot.observe()
    return realistic, ideal


def test_a_miscalibrated_view_is_levelled_to_the_table(views):
    """Seed 17000's camera reports a pose that lifts the table 9 mm and tilts it 0.4°."""
    realistic, _ = views
    height, tilt = table_fit(realistic)
    assert abs(height) > 0.006 and tilt > 0.2  # the error is there to correct
    levelled = level_to_table(realistic, 0.0)
    height, tilt = table_fit(levelled)
    assert abs(height) < 0.0015 and tilt < 0.1
    assert levelled.camera_pose != realistic.camera_pose
    assert np.array_equal(levelled.depth_m, realistic.depth_m)  # only the pose moves


def test_a_view_without_calibration_error_keeps_its_pose(views):
    _, ideal = views
    assert level_to_table(ideal, 0.0) is ideal


def test_a_table_further_off_than_a_calibration_error_leaves_the_pose_as_reported(views, caplog):
    """Turned 3° about the camera, the table is not where a slipped calibration would put
    it: the pose is kept and a warning says to calibrate again."""
    _, ideal = views
    position, rotation = pose_to_arrays(ideal.camera_pose)
    turned = arrays_to_pose(
        position, rotation_about(np.array([1.0, 0.0, 0.0]), np.radians(3)) @ rotation
    )
    off = ideal.model_copy(update={"camera_pose": turned})
    assert level_to_table(off, 0.0) is off
    assert "calibrate the camera again" in caplog.text


def test_a_view_showing_too_little_table_is_left_as_it_is(views):
    _, ideal = views
    blind = ideal.model_copy(
        update={"labels": {i: n for i, n in ideal.labels.items() if n != "table"}}
    )
    assert level_to_table(blind, 0.0) is blind


def test_the_subsampled_back_projection_is_the_full_one_subsampled(views):
    """The levelling fits every third pixel; back-projecting only those gives the same values
    bit for bit, and the pixel rays are shared, read-only."""
    realistic, _ = views
    full = backproject(realistic)
    assert np.array_equal(backproject(realistic, 3), full[::3, ::3], equal_nan=True)
    rays = pixel_rays(realistic)
    assert pixel_rays(realistic) is rays and not rays.flags.writeable
    assert np.array_equal(pixel_rays(realistic, 3), rays[::3, ::3])
