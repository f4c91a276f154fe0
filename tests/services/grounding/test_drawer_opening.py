"""An open drawer seen from afar shows its front panel's top above the rest of its walls: the
opening is the part of the tray in the open, not the panel's line.

The simulator's ground truth is read here, for the tests only.
"""

from __future__ import annotations

import numpy as np

from common.contracts.robot import ResetRequest
from common.lib.perception.burst import BURST_FRAMES, fuse_burst
from common.runtime.settings import GroundingSettings
from services.grounding.vision import VisionModule
from services.sim_robot.scenes import parts
from services.sim_robot.scenes.furniture import PLATE, TRAY_D, TRAY_W
from services.sim_robot.sim import SimRobot
from tests.services.grounding.helpers import skill_for

KEYPOINT = "drawer_rim_center"
ROOM_M = 0.02
"""The grounded centre lies this far inside the exposed tray, room for a cube to drop."""


def test_the_rim_centre_of_a_drawer_whose_front_panel_outvotes_its_walls_is_over_the_tray():
    """Realistic seed 9104 of cube_drawer: the panel's top is the only wall height seen
    over enough cells, and its rectangle is 1.8 cm wide."""
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="cube_drawer", seed=9104, condition="realistic"))
        observation = fuse_burst([robot.observe() for _ in range(BURST_FRAMES)])
        vision = VisionModule(GroundingSettings())
        keypoint = vision.ground(skill_for([KEYPOINT]), observation).grounding.keypoints[KEYPOINT]
        scene = robot.scene
        local = parts.world_to_local(scene.data, "drawer", np.asarray(keypoint.position))
        exposed = scene.drawer_opening_m - PLATE
    front = TRAY_D / 2 - PLATE
    assert front - exposed + ROOM_M < local[0] < front - ROOM_M, local
    assert abs(local[1]) < TRAY_W / 2 - PLATE - ROOM_M, local
