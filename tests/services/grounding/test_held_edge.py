"""A held tool's working edge runs across the axis the tool hangs along (eef z): depth noise
along an oblique view does not tip it out of that plane (realistic cut seed 10003 tipped a
thin blade's edge 19° before); and a blade whose mask returns little depth is measured on the
plane it is pinched in (realistic seed 13004 saw 4 cm of a 14 cm blade, its edge centre
6.7 cm off).

The simulator's ground truth is read here, for the tests only.
"""

from __future__ import annotations

import numpy as np

from common.contracts.robot import ResetRequest
from common.lib.perception.burst import BURST_FRAMES, fuse_burst
from common.lib.perception.held import tool_frame
from common.runtime.settings import GroundingSettings
from services.grounding.vision import VisionModule
from tests.services.grounding.helpers import skill_for

EDGE = "edge_tangent(knife_edge_center)"


def _burst(renders, seed: int):
    """The realistic cut scene of ``seed`` as the pipeline observes it (a fused burst)."""
    robot = renders.robot
    robot.reset(ResetRequest(scene="cut", seed=seed, condition="realistic"))
    return fuse_burst([robot.observe() for _ in range(BURST_FRAMES)])


def _edge_and_angle(renders, seed: int) -> tuple[np.ndarray, np.ndarray, float]:
    """The grounded edge tangent, the observation and its angle to the truth (degrees)."""
    observation = _burst(renders, seed)
    axes = renders.robot.scene.ground_truth_axes()
    truth = next(v for k, v in axes.items() if "edge_tangent" in k)
    grounded = VisionModule(GroundingSettings()).ground(skill_for([EDGE]), observation)
    edge = np.asarray(grounded.grounding.axes[EDGE].vector)
    angle = np.degrees(np.arccos(np.clip(edge @ truth / np.linalg.norm(truth), -1.0, 1.0)))
    return edge, observation, float(angle)


def test_a_blades_edge_lies_across_the_axis_it_hangs_along(renders):
    edge, observation, angle = _edge_and_angle(renders, 10003)
    hanging = tool_frame(observation).rotation[:, 2]
    assert abs(edge @ hanging) < 1e-6
    assert angle < 5.0


def test_a_blade_without_depth_is_measured_on_the_plane_it_is_pinched_in(renders):
    observation = _burst(renders, 13004)
    truth = renders.robot.scene.ground_truth_keypoints()["knife_edge_center"]
    blade = observation.segmentation == next(
        sid for sid, name in observation.labels.items() if name == "knife"
    )
    assert (observation.depth_m[blade] <= 0).mean() > 0.5  # most of the blade returns no depth
    grounded = VisionModule(GroundingSettings()).ground(
        skill_for(["knife_edge_center", EDGE]), observation
    )
    edge_center = np.asarray(grounded.grounding.keypoints["knife_edge_center"].position)
    assert np.linalg.norm(edge_center - truth) < 0.012


def test_an_edge_is_found_when_its_centre_lies_where_the_blade_returned_no_depth(renders):
    # realistic seed 14005: the blade's middle, placed from its seen ends, has 7 of the end
    # band's points within 4 cm; the whole band gives the edge's direction
    _, _, angle = _edge_and_angle(renders, 14005)
    assert angle < 5.0
