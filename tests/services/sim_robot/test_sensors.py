"""The sensor models of the ``realistic`` condition, each on synthetic arrays (pure numpy)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from services.sim_robot.sensors.camera import look_at_rotation, sample_mount, scaled_fovy_deg
from services.sim_robot.sensors.depth import DepthModel, stereo_shadow
from services.sim_robot.sensors.detector import Candidate, DetectorModel, morph
from services.sim_robot.sensors.noise import standard_normal
from services.sim_robot.sensors.rgb import RgbModel, sample_lights
from services.sim_robot.sensors.rig import category_of
from services.sim_robot.world import CAMERA_LOOK_AT_M, CAMERA_POSITION_M, look_at_quat

H, W, F_PX = 240, 320, 300.0
GREY = np.full((H, W, 3), 128, np.uint8)
STUFF = {0: "table"}


def _plane(z_m: float) -> np.ndarray:
    return np.full((H, W), z_m, np.float32)


@pytest.mark.parametrize("z_m", [0.5, 1.2])
def test_depth_noise_grows_with_depth_squared_as_the_model_says(z_m):
    model = DepthModel()
    out = model.apply(_plane(z_m), GREY, F_PX, np.random.default_rng(1))
    valid = out > 0
    assert valid.mean() > 0.99
    measured = float(np.std(out[valid] - z_m))
    expected = math.sqrt(model.sigma_m(z_m) ** 2 + model.quantum_m**2 / 12)
    assert measured == pytest.approx(expected, rel=0.08)
    assert model.sigma_m(0.5) == pytest.approx(0.001, rel=0.1)
    assert model.sigma_m(1.2) == pytest.approx(0.004, rel=0.1)
    steps = out[valid] / model.quantum_m
    assert np.allclose(steps, np.round(steps), atol=1e-3)  # 1 mm quantisation


def test_dark_surfaces_lose_the_seeded_fraction_of_their_depth_pixels():
    rgb = GREY.copy()
    rgb[:, : W // 2] = 12  # left half dark
    model = DepthModel(dark_dropout=0.4)
    out = model.apply(_plane(0.8), rgb, F_PX, np.random.default_rng(2))
    dark_invalid = float((out[:, : W // 2] == 0).mean())
    bright_invalid = float((out[:, W // 2 :] == 0).mean())
    assert dark_invalid == pytest.approx(0.4, abs=0.08)
    assert bright_invalid < 0.01
    specular = np.zeros((H, W), bool)
    specular[:, W // 2 :] = True
    shiny = model.apply(_plane(0.8), GREY, F_PX, np.random.default_rng(2), specular)
    assert float((shiny[:, W // 2 :] == 0).mean()) == pytest.approx(0.4, abs=0.08)


def test_the_stereo_shadow_is_a_band_left_of_a_near_object_as_wide_as_the_disparity_step():
    depth = _plane(1.0)
    depth[80:160, 150:220] = 0.6
    shadow = stereo_shadow(depth.astype(float), depth > 0, F_PX * 0.05)
    width = F_PX * 0.05 * (1 / 0.6 - 1 / 1.0)  # 10 px
    row = shadow[120]
    columns = np.flatnonzero(row)
    assert columns.max() < 150 and columns.min() >= 150 - math.ceil(width) - 1
    assert len(columns) == pytest.approx(width, abs=1.5)
    assert not shadow[:70].any() and not shadow[170:].any()


def test_flying_pixels_appear_between_near_and_far_at_depth_edges():
    depth = _plane(1.0)
    depth[:, W // 2 :] = 0.7
    model = DepthModel(sigma_base_m=0.0, sigma_quad_per_m=0.0, baseline_m=0.0)
    out = model.apply(depth, GREY, F_PX, np.random.default_rng(3))
    between = (out > 0.72) & (out < 0.98)
    assert between.any()
    assert set(np.flatnonzero(between.any(axis=0))) <= {W // 2 - 1, W // 2}


def test_rgb_noise_exposure_and_white_balance():
    flat = np.full((200, 200, 3), 100, np.uint8)
    model = RgbModel(exposure=1.1, white_balance=(1.0, 0.95, 1.05))
    out = model.apply(flat, np.random.default_rng(4)).astype(float)
    assert out.reshape(-1, 3).mean(axis=0) == pytest.approx([110, 104.5, 115.5], abs=0.3)
    expected_sigma = math.sqrt(model.read_noise_dn**2 + model.shot_noise_dn * 110)
    assert out[..., 0].std() == pytest.approx(expected_sigma, rel=0.1)


def test_lights_vary_per_seed_and_aim_at_the_workspace():
    a, b = sample_lights(np.random.default_rng(0)), sample_lights(np.random.default_rng(1))
    assert a[0].position_m != b[0].position_m and a[0].diffuse != b[0].diffuse
    for light in a:
        assert np.linalg.norm(light.direction) == pytest.approx(1.0)
        assert 0.0 < light.diffuse <= 1.0


def test_the_camera_mount_stays_within_its_ranges_and_the_calibration_error_is_bounded():
    for seed in range(50):
        mount = sample_mount(np.random.default_rng(seed), CAMERA_POSITION_M, CAMERA_LOOK_AT_M)
        assert np.all(np.abs(mount.position_m - CAMERA_POSITION_M) <= 0.08)
        assert np.all(np.abs(mount.look_at_m - CAMERA_LOOK_AT_M) <= 0.05)
        assert abs(math.degrees(mount.roll_rad)) <= 3.0
        assert abs(mount.focal_scale - 1.0) <= 0.03
        translation_m, rotation_deg = mount.calibration_error
        assert translation_m <= 0.004 and rotation_deg <= 0.4 + 1e-9
        rotation = mount.rotation()
        assert np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-12)
    nominal = look_at_rotation(CAMERA_POSITION_M, CAMERA_LOOK_AT_M, 0.0)
    quat = look_at_quat(CAMERA_POSITION_M, CAMERA_LOOK_AT_M)
    w, x, y, z = quat
    from_quat = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    assert np.allclose(nominal, from_quat, atol=1e-9)
    assert scaled_fovy_deg(50.0, 1.03) < 50.0 < scaled_fovy_deg(50.0, 0.97)


def _square(top: int, left: int, size: int, segment_id: int, seg: np.ndarray) -> None:
    seg[top : top + size, left : left + size] = segment_id


def test_masks_are_eroded_or_dilated_by_one_to_three_pixels():
    seg = np.full((H, W), 0, np.int32)
    _square(50, 50, 40, 5, seg)
    mask = seg == 5
    changes = set()
    for seed in range(20):
        out, labels = DetectorModel().detect(
            seg, [Candidate(5, "cube", (1, 0, 0))], STUFF, np.random.default_rng(seed)
        )
        detected = out == next(i for i, v in labels.items() if v == "cube")
        match = [k for k in (-3, -2, -1, 1, 2, 3) if np.array_equal(detected, morph(mask, k))]
        assert len(match) == 1, f"seed {seed}: not a 1-3 px erosion/dilation"
        changes.add(match[0])
    assert any(k < 0 for k in changes) and any(k > 0 for k in changes)


class _EveryMaskDilated:
    """A detector's draws with every mask dilated by 2 px, in the listed order."""

    def integers(self, low: int, high: int) -> int:
        return 2

    def choice(self, options: list[int]) -> int:
        return 1

    def permutation(self, n: int) -> np.ndarray:
        return np.arange(n)

    def random(self) -> float:
        return 1.0


def test_a_board_dilated_over_the_thin_mark_on_it_leaves_the_mark_its_own_pixels():
    # a 7 px stroke on the far end of a board: the board is nearer by its median depth, so it
    # is painted last, and its rim dilated 2 px would cover 4 of the stroke's 7 rows
    seg = np.full((H, W), 0, np.int32)
    _square(40, 40, 100, 3, seg)
    seg[60:67, 50:130] = 4
    depth = np.where(seg == 0, 1.0, 0.8).astype(np.float32)
    depth[40:90] = 0.9  # the board's far half
    cands = [Candidate(3, "whiteboard", (0.95, 0.95, 0.95)), Candidate(4, "scribble", (0.9, 0, 0))]
    out, labels = DetectorModel().detect(seg, cands, STUFF, _EveryMaskDilated(), depth)
    mark = next(i for i, v in labels.items() if v == "scribble")
    board = next(i for i, v in labels.items() if v == "whiteboard")
    stroke = seg == 4
    assert np.array_equal((out == mark) & stroke, stroke)
    assert np.array_equal(out == board, morph(seg == 3, 2) & ~stroke)  # its rim elsewhere stays


def test_a_small_object_is_missed_in_some_frames_and_a_tiny_one_never_listed():
    seg = np.full((H, W), 0, np.int32)
    _square(50, 50, 15, 5, seg)  # 225 px: small
    _square(150, 150, 6, 6, seg)  # 36 px: below the minimum
    _square(100, 200, 40, 7, seg)  # 1600 px: large
    cands = [Candidate(5, "nut", (0, 0, 0)), Candidate(6, "bolt", (0.5, 0.5, 0.5))]
    cands.append(Candidate(7, "box", (0.5, 0.3, 0.2)))
    listed = []
    for seed in range(40):
        _, labels = DetectorModel(miss_rate=0.3).detect(
            seg, cands, STUFF, np.random.default_rng(seed)
        )
        listed.append(set(labels.values()))
    nut_seen = sum("nut" in s for s in listed)
    assert 10 < nut_seen < 40
    assert all("bolt" not in s and "box" in s for s in listed)


def test_colour_adjectives_only_where_one_category_has_two_colours():
    seg = np.full((H, W), 0, np.int32)
    _square(20, 20, 30, 3, seg)
    _square(20, 120, 30, 4, seg)
    _square(120, 20, 30, 5, seg)
    cands = [
        Candidate(3, "cube", (0.85, 0.1, 0.1)),
        Candidate(4, "cube", (0.1, 0.3, 0.85)),
        Candidate(5, "ball", (0.1, 0.7, 0.2)),
    ]
    _, labels = DetectorModel(miss_rate=0.0).detect(seg, cands, STUFF, np.random.default_rng(0))
    assert sorted(labels.values()) == ["ball", "blue cube", "red cube", "table"]
    same = [Candidate(3, "block", (0.9, 0.9, 0.8)), Candidate(4, "block", (0.9, 0.9, 0.8))]
    _, labels = DetectorModel(miss_rate=0.0).detect(seg, same, STUFF, np.random.default_rng(0))
    assert sorted(labels.values()) == ["block", "block", "table"]


def test_touching_objects_of_one_category_merge_in_some_frames():
    seg = np.full((H, W), 0, np.int32)
    _square(50, 50, 30, 3, seg)
    _square(50, 80, 30, 4, seg)  # touches the first
    cands = [Candidate(3, "block", (0.9, 0.9, 0.8)), Candidate(4, "block", (0.9, 0.9, 0.8))]
    counts = []
    for seed in range(20):
        _, labels = DetectorModel(merge_rate=0.5).detect(
            seg, cands, STUFF, np.random.default_rng(seed)
        )
        counts.append(sum(v == "block" for v in labels.values()))
    assert 1 in counts and 2 in counts


@pytest.mark.parametrize(
    ("label", "category"),
    [
        ("letter block A", "block"),
        ("black nut", "nut"),
        ("other bolt", "bolt"),
        ("trash 3", "trash"),
        ("white bowl", "bowl"),
        ("pink container", "container"),
        ("orange", "orange"),
        ("soda can", "can"),
        ("red scribble", "scribble"),
        ("start button", "button"),
        ("cutting board", "cutting board"),
    ],
)
def test_scene_labels_become_detector_category_words(label, category):
    assert category_of(label) == category


def test_table_noise_is_standard_normal_and_reproducible():
    a = standard_normal(np.random.default_rng(7), (400, 500))
    b = standard_normal(np.random.default_rng(7), (400, 500))
    assert a.dtype == np.float32 and np.array_equal(a, b)
    assert abs(float(a.mean())) < 0.01 and float(a.std()) == pytest.approx(1.0, abs=0.01)
    assert float((np.abs(a) > 1.96).mean()) == pytest.approx(0.05, abs=0.003)


def test_a_detection_whose_mask_erodes_away_is_not_listed():
    seg = np.full((H, W), 0, np.int32)
    seg[100:111, 100:105] = 6  # 55 px, 5 px wide: gone after an erosion by 3 px
    for seed in range(20):
        out, labels = DetectorModel(miss_rate=0.0, min_pixels=40).detect(
            seg, [Candidate(6, "pin", (0, 0, 0))], STUFF, np.random.default_rng(seed)
        )
        ids = set(np.unique(out).tolist())
        assert all(i in ids for i in labels), f"seed {seed}: a label without pixels"
