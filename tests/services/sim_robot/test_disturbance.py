"""Scripted perturbations (common.contracts.perturbations) in real MuJoCo episodes."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.artifact import TaskRequest
from common.contracts.perturbations import perturbation
from common.contracts.robot import ResetRequest
from services.sim_robot.disturbance import REACH_MAX_M, REACH_MIN_M, Disturber
from services.sim_robot.scenes import parts
from tests.services.sim_robot.conftest import move, tcp_pose


def up(height_m: float) -> np.ndarray:
    return np.array([0.0, 0.0, height_m])


def reset(robot, scene: str, seed: int, disturbance: str | None = None):
    robot.reset(ResetRequest(scene=scene, seed=seed, perturbation=disturbance))
    return robot


def at(robot, position, holding: bool):
    """The robot's state with the TCP put at ``position`` (the trigger reads only this)."""
    return robot.state().model_copy(update={"tcp_pose": tcp_pose(position), "holding": holding})


def yaw_of(robot, body: str) -> float:
    rotation = parts.body_rot(robot.data, body)
    return float(np.arctan2(rotation[1, 0], rotation[0, 0]))


def test_a_grasp_moves_a_fixed_object_once_by_its_shift_away_from_the_gripper(robot):
    reset(robot, "ball_basket", 7)
    before = parts.body_pos(robot.data, "basket").copy()
    ball = parts.body_pos(robot.data, "ball").copy()
    disturber = Disturber(perturbation("basket_moved"), robot.model, robot.data, seed=7)
    assert not disturber.after_step(at(robot, ball + up(0.1), holding=False))
    assert disturber.after_step(at(robot, ball, holding=True))
    assert not disturber.after_step(at(robot, ball, holding=False))
    assert not disturber.after_step(at(robot, ball, holding=True))  # once only
    after = parts.body_pos(robot.data, "basket")
    shift = after - before
    assert np.linalg.norm(shift[:2]) == pytest.approx(0.10, abs=1e-9) and shift[2] == 0.0
    assert np.all(after[:2] >= REACH_MIN_M) and np.all(after[:2] <= REACH_MAX_M)
    away_before = np.linalg.norm(before[:2] - ball[:2])
    assert np.linalg.norm(after[:2] - ball[:2]) >= away_before - 0.05


def test_a_tool_held_from_the_start_is_no_grasp(robot):
    reset(robot, "ball_basket", 7)
    disturber = Disturber(perturbation("basket_moved"), robot.model, robot.data, seed=7)
    far = (0.35, 0.0, 0.4)
    assert not disturber.after_step(at(robot, far, holding=True))
    assert not disturber.after_step(at(robot, far, holding=True))
    assert not disturber.done


def test_coming_near_nudges_a_free_object_and_leaves_it_at_rest(robot):
    reset(robot, "ball_basket", 8)
    ball = parts.body_pos(robot.data, "ball").copy()
    disturber = Disturber(perturbation("ball_nudged"), robot.model, robot.data, seed=8)
    assert not disturber.after_step(at(robot, ball + up(0.3), holding=False))
    assert disturber.after_step(at(robot, ball + up(0.1), holding=False))
    moved = parts.body_pos(robot.data, "ball") - ball
    assert np.linalg.norm(moved[:2]) == pytest.approx(0.05, abs=1e-9)
    assert parts.body_speed(robot.model, robot.data, "ball") == 0.0


def test_a_turn_is_about_the_vertical_through_the_object(robot):
    reset(robot, "pour", 3)
    cup = parts.body_pos(robot.data, "cup").copy()
    yaw = yaw_of(robot, "cup")
    disturber = Disturber(perturbation("cup_rotated"), robot.model, robot.data, seed=3)
    assert disturber.after_step(at(robot, cup + up(0.12), holding=False))
    turned = np.degrees(np.angle(np.exp(1j * (yaw_of(robot, "cup") - yaw))))
    assert turned == pytest.approx(30.0, abs=1e-6)
    np.testing.assert_allclose(parts.body_pos(robot.data, "cup"), cup, atol=1e-9)


def test_the_robot_applies_its_episodes_perturbation_while_it_steps(robot):
    reset(robot, "ball_basket", 8, "ball_nudged")
    ball = parts.body_pos(robot.data, "ball").copy()
    move(robot, ball + up(0.4), seconds=0.4)
    np.testing.assert_allclose(parts.body_pos(robot.data, "ball"), ball, atol=1e-3)
    move(robot, ball + up(0.12), seconds=2.0)
    assert np.linalg.norm((parts.body_pos(robot.data, "ball") - ball)[:2]) > 0.04
    reset(robot, "ball_basket", 8)  # the next episode is undisturbed
    move(robot, ball + up(0.12), seconds=2.0)
    np.testing.assert_allclose(parts.body_pos(robot.data, "ball"), ball, atol=1e-3)


def test_a_perturbation_of_another_scene_is_refused_naming_the_scenes_own():
    with pytest.raises(ValueError, match=r"disturbs scene 'ball_basket', not 'pour'.*cup_rotated"):
        TaskRequest(instruction="pour", scene="pour", perturbation="basket_moved")
    with pytest.raises(ValueError, match=r"unknown perturbation 'basket_move'.*basket_moved"):
        TaskRequest(instruction="x", scene="ball_basket", perturbation="basket_move")
