"""Every scene: builds, settles, renders; depth back-projection; predicate; ground truth."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from common.contracts.errors import NotFoundError
from common.contracts.robot import GripperCommand, ResetRequest, StepRequest
from common.lib.lexicon import common_fixes, is_common_word, is_word
from services.sim_robot.scenes import SCENES
from services.sim_robot.sim import SimRobot, home_command

SEEDS = (0, 1, 2)
REQUIRED_KEYPOINTS = {
    "ball_basket": {"ball_body_center", "basket_rim_center"},
    "cube_drawer": {"cube_body_center", "drawer_rim_center"},
    "phone_call": {"handset_body_center", "phone_base_top_center"},
    "iron_tie": {"iron_sole_center", "tie_left_end", "tie_right_end", "tie_surface_center"},
    "separate_objects": {"white_bowl_rim_center", "pink_container_rim_center"},
    "close_drawer": {"drawer_front_center", "cabinet_front_center"},
    "pour": {"cup_handle_center", "cup_rim_center", "box_rim_center"},
    "ball_basket_obstacle": {"ball_body_center", "basket_rim_center", "wall_top_center"},
    "erase_scribble": {"eraser_bottom_center", "red_scribble_surface_center"},
    "microwave": {"start_button_front_center"},
    "fix_typo": set(),
    "unscrew_nut": {"black_nut_top_center", "bolt_top_center"},
    "cut": {"knife_edge_center", "dough_top_center", "dough_left_end", "dough_right_end"},
    "sweep": {"brush_bristles_bottom", "dustpan_lip_center", "dustpan_inside_center"},
}


def _hold(robot: SimRobot, seconds: float):
    grip = GripperCommand(action="close") if robot.scene.tool else None
    command = home_command(grip)
    return [
        robot.step(StepRequest(command=command, duration_s=0.05))
        for _ in range(round(seconds / 0.05))
    ]


def _backprojection_errors(robot: SimRobot, obs) -> dict[str, float]:
    """Per label: distance between the back-projected centroid of its visible pixels and the
    centroid of the true surface points along the same pixel rays (MuJoCo ray casting)."""
    k_inv = np.linalg.inv(obs.intrinsics.matrix())
    t_base_cam = obs.camera_pose.matrix()
    geom_segment = robot._geom_segment
    errors = {}
    for seg_id, label in obs.labels.items():
        if label in ("table", "robot"):
            continue
        vs, us = np.nonzero((obs.segmentation == seg_id) & (obs.depth_m > 0))
        if len(us) == 0:
            continue
        pick = np.linspace(0, len(us) - 1, min(150, len(us))).astype(int)
        us, vs = us[pick], vs[pick]
        rays_cam = (k_inv @ np.vstack([us, vs, np.ones_like(us)])).T
        points_cam = rays_cam * obs.depth_m[vs, us][:, None]
        points = points_cam @ t_base_cam[:3, :3].T + t_base_cam[:3, 3]
        origin = t_base_cam[:3, 3]
        truths, agree = [], 0
        geom_id = np.zeros(1, dtype=np.int32)
        for ray in rays_cam @ t_base_cam[:3, :3].T:
            direction = ray / np.linalg.norm(ray)
            dist = mujoco.mj_ray(robot.model, robot.data, origin, direction, None, 1, -1, geom_id)
            truths.append(origin + dist * direction)
            agree += geom_id[0] >= 0 and geom_segment[geom_id[0]] == seg_id
        assert agree >= 0.9 * len(us), f"{label}: segmentation disagrees with ray casting"
        errors[label] = float(np.linalg.norm(points.mean(axis=0) - np.mean(truths, axis=0)))
    return errors


@pytest.mark.parametrize("scene", sorted(SCENES))
def test_scene_builds_settles_renders_and_back_projects_for_three_seeds(scene):
    with SimRobot() as robot:
        for seed in SEEDS:
            robot.reset(ResetRequest(scene=scene, seed=seed))
            bodies = robot.scene.free_bodies()
            before = {b: robot.data.xpos[b].copy() for b in bodies}
            _hold(robot, 1.0)
            moved = max(
                (np.linalg.norm(robot.data.xpos[b] - p) for b, p in before.items()), default=0.0
            )
            assert moved < 0.002, f"{scene}/{seed}: an object moved {moved * 1000:.1f} mm at rest"
            obs = robot.observe()
            assert obs.rgb.shape == (480, 640, 3) and obs.rgb.std() > 10
            assert 0.3 < float(np.median(obs.depth_m[obs.depth_m > 0])) < 2.0
            visible = {obs.labels[i] for i in np.unique(obs.segmentation) if i >= 0}
            for obj in robot.scene.objects:
                if obj.label != "beads":  # beads sit inside the cup
                    assert obj.label in visible, f"{scene}/{seed}: {obj.label} not in view"
            for label, error in _backprojection_errors(robot, obs).items():
                assert error < 0.01, f"{scene}/{seed}: {label} back-projects {error:.4f} m off"


@pytest.mark.parametrize("scene", sorted(SCENES))
def test_predicate_false_initially_true_after_scripted_success(scene):
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene=scene, seed=3))
        initial = robot.evaluate()
        assert not initial.success, f"{scene} succeeds before anything happened: {initial}"
        assert initial.predicate
        robot.scene.script_success()
        scripted = robot.evaluate()
        assert scripted.success, f"{scene}: scripted success not recognised: {scripted}"


@pytest.mark.parametrize("scene", sorted(SCENES))
def test_ground_truth_has_the_catalogue_keypoints_and_unit_axes(scene):
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene=scene, seed=4))
        points = robot.scene.ground_truth_keypoints()
        assert REQUIRED_KEYPOINTS[scene] <= set(points)
        for name, point in points.items():
            assert point.shape == (3,) and -0.05 < point[2] < 0.6, name
            assert 0.2 < point[0] < 0.95 and abs(point[1]) < 0.5, name
        for name, axis in robot.scene.ground_truth_axes().items():
            assert abs(np.linalg.norm(axis) - 1.0) < 1e-9, name
        for instruction in robot.scene.instructions:
            assert instruction.strip()
        assert len(robot.scene.instructions) >= 4


def test_fix_typo_shows_one_wrong_letter_and_unique_blocks():
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="fix_typo", seed=5))
        scene = robot.scene
        labels = [o.label for o in scene.objects]
        assert len(labels) == len(set(labels)) == len(scene.word) + 1
        read = scene.reading()
        assert len(read) == len(scene.word)
        assert sum(a != b for a, b in zip(read, scene.word, strict=True)) == 1


@pytest.mark.parametrize("seed", [0, 7, 11])
def test_fix_typo_has_one_fix_in_common_english(seed):
    """The row is no word, and the spare spells a common word at the typo only."""
    with SimRobot() as robot:
        robot.reset(ResetRequest(scene="fix_typo", seed=seed))
        scene = robot.scene
        shown, spare = scene.reading(), scene.word[scene.typo_index]
        assert not is_word(shown)
        assert common_fixes(shown, spare) == [scene.typo_index]
        assert is_common_word(scene.word)


def test_unknown_scene_lists_the_valid_ones():
    with SimRobot() as robot, pytest.raises(NotFoundError, match="ball_basket"):
        robot.reset(ResetRequest(scene="juggle", seed=0))
