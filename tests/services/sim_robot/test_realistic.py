"""The ``realistic`` condition end to end in real MuJoCo: camera mount and calibration error,
detector labels, missed detections, determinism, and physically valid scenes."""

from __future__ import annotations

import re

import numpy as np
import pytest
from pydantic import ValidationError

from common.contracts.artifact import TaskRequest
from common.contracts.robot import ResetRequest
from services.sim_robot.robot_model import ROBOT_ROOT_BODY
from services.sim_robot.scenes import SCENES, parts
from services.sim_robot.scenes.clutter import (
    CATALOGUE,
    FRUIT_WORDS,
    NEAR_M,
    clearance,
    geom_boxes,
)
from services.sim_robot.sensors.detector import COLOUR_NAMES
from services.sim_robot.sensors.rig import category_of
from services.sim_robot.sim import SimRobot
from services.sim_robot.world import CAMERA_POSITION_M

CASES = [("ball_basket", 0), ("fix_typo", 1), ("separate_objects", 2), ("unscrew_nut", 3)]
SETTLE_CASES = [*CASES, ("close_drawer", 1), ("cube_drawer", 1), ("pour", 0), ("sweep", 1)]
TASK_WORDS = {"other", "target", "goal", "spare", "trash 1", "letter", "typo", "word"}


def _realistic(robot: SimRobot, scene: str, seed: int):
    robot.reset(ResetRequest(scene=scene, seed=seed, condition="realistic"))
    return robot.observe()


def test_labels_are_category_words_never_letters_roles_or_task_words():
    with SimRobot() as robot:
        for scene, seed in CASES:
            obs = _realistic(robot, scene, seed)
            assert {"table", "robot"} <= set(obs.labels.values())
            for label in obs.labels.values():
                words = label.split()
                assert all(len(w) > 1 and not re.search(r"\d", w) for w in words), label
                assert not TASK_WORDS & {label, *words}, label
                if len(words) > 1 and words[0] in COLOUR_NAMES:
                    same = [v for v in obs.labels.values() if v.endswith(" " + words[-1])]
                    assert len(set(same)) > 1, f"{label}: a colour without a look-alike"
            ids = {int(i) for i in np.unique(obs.segmentation) if i >= 0}
            assert ids <= set(obs.labels), f"{scene}/{seed}: unlabelled segment ids"


def test_the_camera_moves_per_seed_and_its_reported_pose_carries_a_small_error():
    with SimRobot() as robot:
        positions = []
        for scene, seed in CASES[:3]:
            obs = _realistic(robot, scene, seed)
            true = robot.data.cam_xpos[robot._camera.camera_id]
            reported = np.array(obs.camera_pose.position)
            assert 0.0 < np.linalg.norm(reported - true) <= 0.004
            assert np.all(np.abs(true - CAMERA_POSITION_M) <= 0.08)
            positions.append(true.copy())
        assert len({tuple(np.round(p, 4)) for p in positions}) == 3


def test_realistic_differs_from_ideal_and_is_reproducible():
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="ball_basket", seed=5))
        ideal = robot.observe()
        first = _realistic(robot, "ball_basket", 5)
        second_frame = robot.observe()
        again = _realistic(robot, "ball_basket", 5)
    assert not np.array_equal(ideal.rgb, first.rgb)
    assert not np.array_equal(ideal.depth_m, first.depth_m)
    assert np.array_equal(first.rgb, again.rgb) and np.array_equal(first.depth_m, again.depth_m)
    assert np.array_equal(first.segmentation, again.segmentation)
    assert not np.array_equal(first.rgb, second_frame.rgb)  # each frame draws its own noise


def test_a_small_object_is_missed_in_some_frames():
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="unscrew_nut", seed=1, condition="realistic"))
        seen = ["nut" in robot.observe().labels.values() for _ in range(16)]
    assert 0 < sum(seen) < len(seen), seen


def test_the_detector_reads_an_object_in_full_view_as_unoccluded_whatever_its_shape():
    """The detector's "mostly occluded" test compares an object's visible pixels with its
    unoccluded silhouette (the hull of its geoms projected into the image): a long flat tie,
    a ball and a basket in full view fill about all of it — against a bounding sphere's disc
    the tie would read 60% hidden and be missed in a third of the frames — while a phone
    base under its handset fills clearly less."""
    fill = {}
    with SimRobot() as robot:
        for scene, seed in [("iron_tie", 14006), ("ball_basket", 14000), ("phone_call", 14000)]:
            robot.reset(ResetRequest(scene=scene, seed=seed, condition="realistic"))
            robot.observe()
            rendered_ids = robot._render()[2]
            for cand in robot._sensor.candidates:
                visible = int((rendered_ids == cand.segment_id).sum())
                fill[cand.category] = visible / cand.expected_px
    for category in ("tie", "ball", "basket", "handset"):
        assert 0.9 < fill[category] < 1.35, (category, fill[category])
    assert fill["phone"] < 0.8


def _settles_in_view(robot: SimRobot, scene: str, seed: int) -> None:
    robot.reset(ResetRequest(scene=scene, seed=seed, condition="realistic"))
    data = robot.data
    distractors = [o for o in robot.scene.objects if o.body.startswith("distractor_")]
    assert 1 <= len(distractors) <= 3
    worst = min((float(data.contact[i].dist) for i in range(data.ncon)), default=0.0)
    assert worst > -0.002, f"{scene}/{seed}: contact {worst * 1000:.1f} mm deep"
    bodies = robot.scene.free_bodies()
    before = {b: data.xpos[b].copy() for b in bodies}
    for _ in range(round(0.5 / robot.model.opt.timestep)):
        robot._physics_step()
    moved = max((np.linalg.norm(data.xpos[b] - p) for b, p in before.items()), default=0.0)
    assert moved < 0.002, f"{scene}/{seed}: an object moved {moved * 1000:.1f} mm at rest"
    robot.observe()
    _, _, segments = robot._camera.render(data, robot._geom_segment)
    for seg_id, label in robot._labels.items():  # the renderer's view: placements in sight
        if label != "beads" and not label.startswith("distractor"):
            assert (segments == seg_id).sum() >= 80, f"{scene}/{seed}: {label} out of view"


@pytest.mark.parametrize(("scene", "seed"), SETTLE_CASES)
def test_realistic_scenes_settle_at_rest_without_interpenetration_in_view(scene, seed):
    with SimRobot() as robot:
        _settles_in_view(robot, scene, seed)


@pytest.mark.slow
@pytest.mark.parametrize("scene", sorted(SCENES))
def test_every_realistic_scene_settles_in_view_and_its_predicate_works(scene):
    with SimRobot() as robot:
        for seed in (0, 1):
            _settles_in_view(robot, scene, seed)
        robot.reset(ResetRequest(scene=scene, seed=3, condition="realistic"))
        assert not robot.evaluate().success
        robot.scene.script_success()
        assert robot.evaluate().success


def test_distractors_come_from_the_catalogue_and_never_share_a_task_category():
    assert len({d.category for d in CATALOGUE}) >= 8
    with SimRobot() as robot:
        for scene, seed in [("separate_objects", 0), ("pour", 1), ("ball_basket", 2)]:
            robot.reset(ResetRequest(scene=scene, seed=seed, condition="realistic"))
            objects = robot.scene.objects
            extra = [category_of(o.label) for o in objects if o.body.startswith("distractor_")]
            task = {category_of(o.label) for o in objects if not o.body.startswith("distractor_")}
            assert extra and not set(extra) & task, (scene, extra, task)
            if scene == "separate_objects":
                assert not set(extra) & FRUIT_WORDS


def test_a_realistic_depth_frame_carries_the_model_noise_and_holes_on_the_real_render():
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="unscrew_nut", seed=0, condition="realistic"))
        obs = robot.observe()
        rgb, truth, segments = robot._camera.render(robot.data, robot._geom_segment)
        model = robot._sensor.rig.depth
    table = (segments == 0) & (truth > 0)
    interior = table.copy()  # away from every edge: no flying pixels, no shadow
    for axis in (0, 1):
        for shift in (-3, 3):
            interior &= np.roll(table, shift, axis=axis)
    error = obs.depth_m.astype(float) - truth
    for lo, hi in ((0.9, 1.0), (1.25, 1.35)):
        band = interior & (truth > lo) & (truth < hi) & (obs.depth_m > 0)
        assert band.sum() > 2000
        expected = np.sqrt(model.sigma_m((lo + hi) / 2) ** 2 + model.quantum_m**2 / 12)
        assert float(np.std(error[band])) == pytest.approx(expected, rel=0.15), (lo, hi)
    dark_or_shiny = (truth > 0) & (rgb.mean(axis=2) < 25)
    nut = segments == next(i for i, v in robot._labels.items() if v == "black nut")
    holes = (obs.depth_m == 0) & (truth > 0)
    assert holes[dark_or_shiny | nut].mean() > 0.1  # the black nut and dark pixels lose depth
    assert holes[interior].mean() < 0.03  # the table keeps it (but in dark shadows)


def test_the_condition_defaults_to_ideal_on_the_wire_and_rejects_unknown_values():
    old = ResetRequest.model_validate_json('{"scene": "ball_basket", "seed": 2}')
    assert old.condition == "ideal"
    task = TaskRequest.model_validate_json('{"instruction": "x", "scene": "ball_basket"}')
    assert task.condition == "ideal"
    with pytest.raises(ValidationError, match="'ideal' or 'realistic'"):
        ResetRequest(scene="ball_basket", condition="noisy")


def test_the_first_distractor_stands_near_a_task_object_and_clear_of_all():
    with SimRobot() as robot:
        for scene, seed in [("ball_basket", 1), ("pour", 2), ("microwave", 0)]:
            robot.reset(ResetRequest(scene=scene, seed=seed, condition="realistic"))
            model, data = robot.model, robot.data
            first = next(o for o in robot.scene.objects if o.body.startswith("distractor_"))
            clutter = {o.body for o in robot.scene.objects if o.body.startswith("distractor_")}
            skip = parts.body_geoms(model, "table") | parts.body_geoms(model, ROBOT_ROOT_BODY)
            for body in clutter:
                skip |= parts.body_geoms(model, body)
            boxes = geom_boxes(model, data, [g for g in range(model.ngeom) if g not in skip])
            item = next(d for d in CATALOGUE if d.category == first.label)
            gap = clearance(data.body(first.body).xpos[:2], item.footprint_m, boxes)
            assert 0.02 < gap < NEAR_M + 0.005, f"{scene}/{seed}: {first.label} {gap:.3f} m away"
