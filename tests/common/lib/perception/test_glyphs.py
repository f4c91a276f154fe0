"""Letter reading from real MuJoCo renders of the fix_typo scene, ideal and realistic."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from common.contracts.errors import GroundingError
from common.contracts.robot import ResetRequest
from common.lib.perception.burst import BURST_FRAMES, fuse_burst
from common.lib.perception.glyphs import LETTERS, read_glyph, render_glyph, templates
from common.lib.perception.pointcloud import project
from services.sim_robot.scenes import parts
from services.sim_robot.scenes.manipulation import BLOCK_HALF
from services.sim_robot.sim import SimRobot

SEEDS = (0, 1, 3)
MERGED_PX = 1000
"""A realistic detection this large holds two blocks merged; no single letter to read."""


def _block_masks(robot: SimRobot, observation) -> dict[str, np.ndarray]:
    """Ground truth: each letter's mask, found by the pixel of its top centre (test only)."""
    masks = {}
    for letter in robot.scene.letters:
        centre = parts.body_pos(robot.data, f"letter_block_{letter.lower()}")
        top = np.add(centre, np.array([0.0, 0.0, BLOCK_HALF]))
        u, v = np.rint(project(observation, top[None])[0]).astype(int)
        window = observation.segmentation[v - 1 : v + 2, u - 1 : u + 2].ravel()
        found = Counter(window[window >= 0].tolist()).most_common(1)
        if not found or "block" not in observation.labels[found[0][0]]:
            continue  # missed by the realistic detector
        mask = observation.segmentation == found[0][0]
        if mask.sum() < MERGED_PX:
            masks[letter] = mask
    return masks


@pytest.fixture(scope="module")
def robot():
    with SimRobot() as sim:
        yield sim


@pytest.mark.parametrize("condition", ["ideal", "realistic"])
def test_every_block_letter_is_read_surely(robot: SimRobot, condition: str):
    read = 0
    for seed in SEEDS:
        robot.reset(ResetRequest(scene="fix_typo", seed=seed, condition=condition))
        obs = robot.observe()
        for letter, mask in _block_masks(robot, obs).items():
            glyph = read_glyph(obs.rgb, obs.depth_m, mask, obs.intrinsics, obs.camera_pose)
            assert (glyph.letter, glyph.sure) == (letter, True), f"{condition} {seed}: {glyph}"
            read += 1
    assert read >= 3 * len(SEEDS)


@pytest.mark.parametrize(
    ("seed", "letter", "why"),
    [
        (13000, "E", "its front face is hidden behind a can standing in front of it"),
        (13001, "E", "its mask, dilated over the next block, takes a sliver of that top"),
    ],
)
def test_a_block_is_read_from_what_of_it_is_seen(robot: SimRobot, seed, letter, why):
    robot.reset(ResetRequest(scene="fix_typo", seed=seed, condition="realistic"))
    obs = fuse_burst([robot.observe() for _ in range(BURST_FRAMES)])
    mask = _block_masks(robot, obs)[letter]
    glyph = read_glyph(obs.rgb, obs.depth_m, mask, obs.intrinsics, obs.camera_pose)
    assert (glyph.letter, glyph.sure) == (letter, True), f"{why}: {glyph}"


def test_too_few_valid_depth_pixels_raise_a_grounding_error(robot: SimRobot):
    robot.reset(ResetRequest(scene="fix_typo", seed=0, condition="ideal"))
    obs = robot.observe()
    mask = next(iter(_block_masks(robot, obs).values()))
    depth = obs.depth_m.copy()
    vv, uu = np.nonzero(mask)
    depth[vv[10:], uu[10:]] = 0.0  # only 10 returns left on the block
    with pytest.raises(GroundingError, match="valid depth"):
        read_glyph(obs.rgb, depth, mask, obs.intrinsics, obs.camera_pose)


def test_a_blank_white_block_is_not_sure(robot: SimRobot):
    robot.reset(ResetRequest(scene="fix_typo", seed=0, condition="ideal"))
    obs = robot.observe()
    mask = next(iter(_block_masks(robot, obs).values()))
    rgb = obs.rgb.copy()
    rgb[mask] = 240
    glyph = read_glyph(rgb, obs.depth_m, mask, obs.intrinsics, obs.camera_pose)
    assert not glyph.sure, glyph


def test_templates_are_normalised_and_distinct():
    bank = templates()
    assert bank.shape[:2] == (len(LETTERS), 4)
    assert np.allclose(np.linalg.norm(bank, axis=-1), 1.0)
    assert np.allclose(bank.mean(axis=-1), 0.0, atol=1e-9)
    upright = bank[:, 0]
    similarity = upright @ upright.T - np.eye(len(LETTERS)) * 2
    assert similarity.max() < 0.97  # O and Q are the closest pair (0.96)
    glyph = render_glyph("A")
    assert glyph.min() < 0.2 and glyph.max() > 0.9
