"""Targeted feedback to the Vision Module: text phrases, structured edits, retries."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.artifact import Feedback
from common.contracts.errors import GroundingError
from common.runtime.settings import GroundingSettings
from services.grounding.feedback import Shift, UseOther, parse_feedback
from services.grounding.vision import VisionModule
from tests.services.grounding.helpers import skill_for

VISION = VisionModule(GroundingSettings())
BALL = ["ball_body_center", "along(eef_tcp,ball_body_center)", "basket_rim_center"]


def feedback(**kwargs) -> Feedback:
    return Feedback(run_id="r1", stage="grounding", **kwargs)


@pytest.mark.parametrize(
    ("text", "offset"),
    [
        ("ball_body_center is 2 cm further left", (0, 0.02, 0)),
        ("ball_body_center should be 15 mm more right", (0, -0.015, 0)),
        ("move ball_body_center 0.01 m up", (0, 0, 0.01)),
        ("Ball_Body_Center is 3 cm too far forward", (-0.03, 0, 0)),
        ("ball_body_center is 1 cm toward the robot", (-0.01, 0, 0)),
    ],
)
def test_parse_shift(text, offset):
    (shift,) = parse_feedback(text)
    assert isinstance(shift, Shift) and shift.keypoint == "ball_body_center"
    assert shift.offset_m == pytest.approx(offset)


def test_parse_several_and_bad_feedback():
    corrections = parse_feedback("use the other nut; bolt_top_center is 5 mm lower")
    assert isinstance(corrections[0], UseOther) and corrections[0].phrase == "nut"
    assert corrections[1].offset_m == pytest.approx((0, 0, -0.005))
    with pytest.raises(GroundingError) as info:
        parse_feedback("the ball looks wrong")
    assert "the ball looks wrong" in str(info.value) and "use the other <object>" in str(info.value)


@pytest.fixture(scope="module")
def basket(renders):
    return renders.get("ball_basket", 0).observation


def test_a_shift_moves_only_that_keypoint_and_recomputes_derived_axes(basket):
    skill = skill_for(BALL)
    before = VISION.ground(skill, basket).grounding
    after = VISION.ground(
        skill,
        basket,
        feedback=feedback(text="ball_body_center is 2 cm further left"),
        previous=before,
    ).grounding
    moved = np.array(after.keypoints["ball_body_center"].position)
    assert moved - np.array(before.keypoints["ball_body_center"].position) == pytest.approx(
        [0, 0.02, 0]
    )
    assert after.keypoints["ball_body_center"].evidence.method == "edit"
    assert after.keypoints["basket_rim_center"] == before.keypoints["basket_rim_center"]
    tcp = np.array(after.keypoints["eef_tcp"].position)
    expected = (moved - tcp) / np.linalg.norm(moved - tcp)
    assert after.axes["along(eef_tcp,ball_body_center)"].vector == pytest.approx(expected)


def test_shifting_an_unknown_keypoint_lists_the_grounded_ones(basket):
    skill = skill_for(BALL)
    before = VISION.ground(skill, basket).grounding
    with pytest.raises(GroundingError, match="grounded: ball_body_center, basket_rim_center"):
        VISION.ground(
            skill, basket, feedback=feedback(text="move cup_rim_center 1 cm up"), previous=before
        )


def _distractor_scene(renders):
    """The first unscrew_nut seed with a second nut and bolt (seed 8 as the scenes are now)."""
    for seed in range(12):
        rendered = renders.get("unscrew_nut", seed)
        others = [lb for lb in rendered.observation.labels.values() if lb.endswith(" nut")]
        if len(others) == 2:
            return rendered, next(lb for lb in others if lb != "black nut")
    pytest.fail("no unscrew_nut seed in 0–11 has a second nut")


def test_use_the_other_object(renders):
    rendered, other = _distractor_scene(renders)
    skill = skill_for(["black_nut_top_center", "bolt_top_center"])
    before = VISION.ground(skill, rendered.observation).grounding
    after = VISION.ground(
        skill, rendered.observation, feedback=feedback(text="use the other nut"), previous=before
    ).grounding
    moved = after.keypoints["black_nut_top_center"]
    assert moved.object == other and moved.evidence.segment_label == other
    direct = VISION.ground(
        skill_for([other.replace(" ", "_") + "_top_center"]), rendered.observation
    ).grounding
    assert moved.position == pytest.approx(next(iter(direct.keypoints.values())).position)
    assert (
        np.linalg.norm(np.array(moved.position) - rendered.keypoints["black_nut_top_center"]) > 0.05
    )
    assert after.keypoints["bolt_top_center"] == before.keypoints["bolt_top_center"]
    bolt = VISION.ground(
        skill, rendered.observation, feedback=feedback(text="use the other bolt"), previous=before
    ).grounding
    assert bolt.keypoints["bolt_top_center"].object == "other bolt"
    with pytest.raises(
        GroundingError, match="no other visible object of the same kind as the ball"
    ):
        VISION.ground(
            skill_for(["ball_body_center"]),
            renders.get("ball_basket", 0).observation,
            feedback=feedback(text="use the other ball"),
            previous=VISION.ground(
                skill_for(["ball_body_center"]), renders.get("ball_basket", 0).observation
            ).grounding,
        )


def test_structured_edit_and_retry(basket):
    skill = skill_for(BALL)
    before = VISION.ground(skill, basket).grounding
    edited = VISION.ground(
        skill, basket, feedback=feedback(edit={"ball_body_center": "0.5,0.1,0.03"}), previous=before
    )
    assert edited.provider == "edit"
    assert edited.grounding.keypoints["ball_body_center"].position == (0.5, 0.1, 0.03)
    assert edited.grounding.keypoints["ball_body_center"].evidence.method == "edit"
    retried = VISION.ground(skill, basket, feedback=feedback(retry=True), previous=edited.grounding)
    assert retried.grounding == before
