"""Re-grounding while a program runs (VisionModule.reground), on real MuJoCo renders: a moved
object is followed, a still one keeps its values, a held one is left alone, one hidden where
it was keeps its values, and one gone from the cell is a clear error."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.errors import GroundingError
from common.contracts.perturbations import perturbation
from common.contracts.robot import ResetRequest, StepRequest
from common.runtime.settings import load_settings
from services.agents.heuristic.decomposer import decompose
from services.agents.heuristic.skill_generator import generate
from services.grounding.grounder import GroundingContext
from services.grounding.tracking import (
    Track,
    room_to_hide,
    support_motion,
    support_of,
    track_objects,
)
from services.grounding.vision import VisionModule
from services.sim_robot.disturbance import Disturber
from services.sim_robot.scenes import parts
from services.sim_robot.sim import SimRobot, home_command
from tests.services.sim_robot.conftest import tcp_pose

INSTRUCTION = "Put the ball into the basket"


@pytest.fixture
def robot():
    with SimRobot() as sim:
        yield sim


def first_grounding(robot, seed: int):
    """The run-start view, the heuristic skill and its grounding (ideal sensing)."""
    robot.reset(ResetRequest(scene="ball_basket", seed=seed))
    observation = robot.observe()
    skill = generate(INSTRUCTION, observation, decompose(INSTRUCTION, observation))
    vision = VisionModule(load_settings().grounding)
    context = GroundingContext(observation)
    return vision, skill, context, vision.ground(skill, context).grounding


def disturb(robot, name: str, seed: int, *, holding: bool = True) -> None:
    """Apply a perturbation of the suite now (its trigger fired)."""
    disturber = Disturber(perturbation(name), robot.model, robot.data, seed)
    disturber.after_step(robot.state().model_copy(update={"holding": False}))
    ball = parts.body_pos(robot.data, "ball")
    state = robot.state().model_copy(update={"holding": holding, "tcp_pose": tcp_pose(ball)})
    assert disturber.after_step(state)


def observe_now(robot) -> GroundingContext:
    """A new view of the world as it is now (one control tick on, so the camera renders
    again)."""
    robot.step(StepRequest(command=home_command(), duration_s=0.02))
    return GroundingContext(robot.observe())


def reground(vision, skill, before, previous, after, *, keep=()):
    features = sorted(str(f) for f in skill.features())
    views = {1: before, 2: after}
    return vision.reground(
        skill,
        after,
        previous,
        features,
        keep_objects=list(keep),
        made_from=1,
        view=views.__getitem__,
        names=before,
    ).grounding


def test_a_moved_basket_is_followed_and_the_still_ball_keeps_its_values(robot):
    vision, skill, before, previous = first_grounding(robot, 5)
    disturb(robot, "basket_moved", 5)
    after = observe_now(robot)
    updated = reground(vision, skill, before, previous, after)
    old, new = (g.keypoints["basket_rim_center"].position for g in (previous, updated))
    assert np.linalg.norm(np.subtract(new, old)[:2]) == pytest.approx(0.10, abs=0.01)
    ball = updated.keypoints["ball_body_center"]
    assert ball.position == previous.keypoints["ball_body_center"].position
    assert "kept" in ball.evidence.note and ball.evidence.observation == 1
    assert updated.keypoints["basket_rim_center"].evidence.observation is None


def test_a_held_object_is_not_grounded_again(robot):
    vision, skill, before, previous = first_grounding(robot, 5)
    parts.teleport(robot.model, robot.data, "ball", [0.45, 0.0, 0.3])  # "in the gripper"
    after = observe_now(robot)
    updated = reground(vision, skill, before, previous, after, keep=["ball"])
    held = updated.keypoints["ball_body_center"]
    assert held.position == previous.keypoints["ball_body_center"].position
    assert held.evidence.observation == 1  # measured in the first view, not this one


def test_an_object_hidden_where_it_was_keeps_its_values(robot):
    vision, skill, before, previous = first_grounding(robot, 5)
    basket = parts.body_pos(robot.data, "basket").copy()
    # the ball, lifted, hangs between the camera and the basket: the basket is partly hidden
    camera = robot.observe().camera_pose.position
    between = basket + 0.35 * (np.asarray(camera) - basket) + [0, 0, 0.06]
    parts.teleport(robot.model, robot.data, "ball", between)
    after = observe_now(robot)
    tracks = track_objects({"basket": (before.scene, "basket")}, after.scene)
    assert tracks["basket"].hidden and tracks["basket"].left_share < 0.05
    assert np.linalg.norm(tracks["basket"].shift) > 0.02  # its visible rest seems to move
    updated = reground(vision, skill, before, previous, after, keep=["ball"])
    kept = updated.keypoints["basket_rim_center"]
    assert kept.position == previous.keypoints["basket_rim_center"].position
    assert "hidden in the re-observation" in kept.evidence.note


def test_an_object_taken_out_of_the_cell_is_a_clear_error(robot):
    vision, skill, before, previous = first_grounding(robot, 6)
    disturb(robot, "basket_taken", 6)
    after = observe_now(robot)
    with pytest.raises(GroundingError, match=r"basket is no longer in view.*place is empty"):
        reground(vision, skill, before, previous, after)


def test_an_object_that_may_be_behind_another_is_not_taken_for_gone(robot):
    """The ball rolled behind the basket, out of the detector's sight, its place empty: it
    may be hidden there, so its values are kept; the basket taken away has nothing that
    could hide it, so it is gone."""
    robot.reset(ResetRequest(scene="ball_basket", seed=6))
    camera = np.asarray(robot.observe().camera_pose.position)
    basket = parts.body_pos(robot.data, "basket")
    away = (basket - camera)[:2] / np.linalg.norm((basket - camera)[:2])
    beside = np.array([-away[1], away[0]])
    parts.teleport(robot.model, robot.data, "ball", [*(basket[:2] + 0.15 * beside), 0.04])
    before = observe_now(robot).scene
    parts.teleport(robot.model, robot.data, "ball", [*(basket[:2] + 0.12 * away), 0.04])
    after = GroundingContext(relabelled(observe_now(robot).observation, {"ball": None})).scene
    track = track_objects({"ball": (before, "ball")}, after)["ball"]
    assert track.label is None and track.left_share > 0.8
    assert room_to_hide(before, "ball", after) and not track.lost
    disturb(robot, "basket_taken", 6)
    gone = observe_now(robot).scene
    assert not room_to_hide(before, "basket", gone)
    assert track_objects({"basket": (before, "basket")}, gone)["basket"].lost


def relabelled(observation, names: dict[str, str | None]):
    """``observation`` as a detector might list it in another frame: labels renamed, or
    dropped (None: its pixels become the table's)."""
    labels = dict(observation.labels)
    segmentation = observation.segmentation.copy()
    table = next(sid for sid, name in labels.items() if name == "table")
    for sid, name in list(labels.items()):
        if name in names and names[name] is None:
            segmentation[segmentation == sid] = table
            del labels[sid]
        elif name in names:
            labels[sid] = names[name]
    return observation.model_copy(update={"labels": labels, "segmentation": segmentation})


def test_identity_follows_kind_place_and_colour_not_the_detectors_words(robot):
    robot.reset(ResetRequest(scene="erase_scribble", seed=1))
    first = robot.observe()
    before = GroundingContext(first).scene
    # the red one lost its adjective: still the red one
    renamed = GroundingContext(relabelled(first, {"red scribble": "scribble"})).scene
    red = {"red scribble": (before, "red scribble")}
    assert track_objects(red, renamed)["red scribble"].label == "scribble"
    # the red one is hidden and the blue one lost its adjective: not the red one
    swapped = relabelled(first, {"red scribble": None, "blue scribble": "scribble"})
    track = track_objects(red, GroundingContext(swapped).scene)
    assert track["red scribble"].label is None and not track["red scribble"].lost


def test_two_objects_last_seen_in_different_views_never_take_one_label(robot):
    robot.reset(ResetRequest(scene="ball_basket", seed=5))
    first = robot.observe()
    earlier = GroundingContext(first).scene
    later = GroundingContext(relabelled(first, {"ball": "red ball"})).scene
    tracks = track_objects({1: (earlier, "ball"), 2: (later, "red ball")}, earlier)
    assert sorted(str(t.label) for t in tracks.values()) == ["None", "ball"]


def test_a_hidden_object_moves_with_what_it_lies_on(robot):
    """The scribble is drawn on the whiteboard, the ball lies on the table (which never
    moves); a moved whiteboard's registered motion is the scribble's."""
    robot.reset(ResetRequest(scene="erase_scribble", seed=2))
    before = GroundingContext(robot.observe()).scene
    scribble = next(label for label in set(before.labels.values()) if "scribble" in label)
    assert support_of(before, scribble) == "whiteboard"
    assert support_of(before, scribble, held=["whiteboard"]) is None
    board = parts.body_pos(robot.data, "whiteboard")
    disturber = Disturber(perturbation("board_moved"), robot.model, robot.data, 2)
    assert disturber.after_step(robot.state().model_copy(update={"tcp_pose": tcp_pose(board)}))
    shift = parts.body_pos(robot.data, "whiteboard") - board
    assert np.linalg.norm(shift[:2]) == pytest.approx(0.03, abs=0.002)
    after = observe_now(robot).scene
    motion = support_motion(before, scribble, after)
    assert motion is not None
    assert np.linalg.norm(motion.translation[:2] - shift[:2]) < 0.01
    robot.reset(ResetRequest(scene="ball_basket", seed=2))
    assert support_of(GroundingContext(robot.observe()).scene, "ball") is None


def test_without_a_registration_a_keypoint_moves_only_with_its_objects_points():
    """A nut under the hovering gripper: its median moved 1 cm (part of it hidden), its top
    re-measured 4 cm away is not believed; a nut whose points all moved 4 cm is."""
    old, new = np.array([0.50, -0.08, 0.03]), np.array([0.53, -0.05, 0.03])
    still = Track(
        "nut", hidden=False, hidden_share=0.0, left_share=0.0, shift=np.array([0.004, 0.01, 0.0])
    )
    assert np.array_equal(still.expected_point(old, new), old)
    moved = Track("nut", hidden=False, hidden_share=0.0, left_share=0.0, shift=new - old)
    assert moved.expected_point(old, new) is None
