"""The tool in hand on rendered scenes (real MuJoCo): which segment, and its working end.

Ground truth comes from the simulator and is read by the test only.
"""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.robot import ResetRequest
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
