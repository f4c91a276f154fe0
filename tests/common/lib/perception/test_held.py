"""The tool in hand on rendered scenes (real MuJoCo): which segment, and its working end.

Ground truth comes from the simulator and is read by the test only.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from common.contracts.errors import GroundingError
from common.contracts.robot import ResetRequest
from common.lib.perception.burst import BURST_FRAMES, fuse_burst
from common.lib.perception.held import held_label, tool_frame, working_end
from common.lib.perception.pointcloud import SceneCloud
from services.sim_robot.sim import SimRobot

TOOLS = {"iron_tie": "iron", "cut": "knife", "sweep": "brush", "erase_scribble": "eraser"}
FACES = {
    "iron": "iron_sole_center",
    "knife": "knife_edge_center",
    "brush": "brush_bristles_bottom",
    "eraser": "eraser_bottom_center",
}


@pytest.fixture(scope="module")
def views():
    out = {}
    with SimRobot() as robot:
        for scene in [*TOOLS, "ball_basket"]:
            robot.reset(ResetRequest(scene=scene, seed=0))
            out[scene] = (SceneCloud(robot.observe()), robot.scene.ground_truth_keypoints())
    return out


def test_the_tool_in_hand_is_the_segment_at_the_fingers(views):
    for scene, tool in TOOLS.items():
        assert held_label(views[scene][0]) == tool, scene
    assert held_label(views["ball_basket"][0]) is None  # the gripper holds nothing


def test_nothing_is_held_when_the_gripper_says_so(views):
    cloud, _ = views["iron_tie"]
    state = cloud.observation.robot_state.model_copy(update={"holding": False})
    open_hand = SceneCloud(cloud.observation.model_copy(update={"robot_state": state}))
    assert held_label(open_hand) is None


def test_the_working_end_is_the_far_end_along_the_approach_axis(views):
    for scene, tool in TOOLS.items():
        cloud, truth = views[scene]
        end = working_end(cloud.object(tool), tool_frame(cloud.observation))
        assert np.linalg.norm(end.center - truth[FACES[tool]]) < 0.015, tool


def _with_points(cloud, extra):
    """``cloud`` with ``extra`` base-frame points added (a mask spilling onto the background)."""
    n = len(extra)
    return dataclasses.replace(
        cloud,
        points=np.vstack([cloud.points, extra]),
        pixels=np.vstack([cloud.pixels, np.zeros((n, 2), dtype=cloud.pixels.dtype)]),
        normals=np.vstack([cloud.normals, np.full((n, 3), np.nan)]),
        weights=np.concatenate([cloud.weights, np.ones(n)]),
    )


def test_points_not_joined_to_the_fingers_are_not_the_tool(views):
    # a dilated mask and flying pixels put some of the tool's points on the floor behind it
    cloud, truth = views["iron_tie"]
    frame = tool_frame(cloud.observation)
    rng = np.random.default_rng(0)
    floor = np.array([-0.25, -0.27, 0.0]) + rng.normal(0.0, 0.01, (40, 3))
    flying = frame.origin + np.array([0.0, 0.0, -0.2]) + rng.uniform(-0.1, 0.1, (20, 3))
    spilled = _with_points(cloud.object("iron"), np.vstack([floor, flying]))
    end = working_end(spilled, frame)
    assert np.linalg.norm(end.center - truth["iron_sole_center"]) < 0.015
    assert not end.band[-60:].any()


def test_a_tool_not_at_the_fingers_cannot_be_measured(views):
    cloud, _ = views["iron_tie"]
    frame = tool_frame(cloud.observation)
    iron = cloud.object("iron")
    away = dataclasses.replace(iron, points=iron.points + np.array([0.3, 0.0, 0.0]))
    with pytest.raises(GroundingError, match="joined to them"):
        working_end(away, frame)


def test_an_end_the_view_does_not_show_ending_is_not_the_middle_of_the_seen_extent():
    # realistic sweep: the brush's far end (from the camera) loses its depth returns, so the
    # seen bristles stop short on one side; the gripper's axis keeps the face centred
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="sweep", seed=2001, condition="realistic"))
        observation = fuse_burst([robot.observe() for _ in range(BURST_FRAMES)])
        truth = robot.scene.ground_truth_keypoints()["brush_bristles_bottom"]
    cloud = SceneCloud(observation)
    frame = tool_frame(observation)
    seen_only = working_end(cloud.object("brush"), frame)
    end = working_end(cloud.object("brush"), frame, observation=observation)
    assert (
        np.linalg.norm(frame.local(seen_only.center[None])[0, :2] - frame.local(truth[None])[0, :2])
        > 0.015
    )
    lateral = frame.local(end.center[None])[0, :2] - frame.local(truth[None])[0, :2]
    assert np.linalg.norm(lateral) < 0.005
    assert abs(frame.local(end.center[None])[0, 2] - frame.local(truth[None])[0, 2]) < 0.008
