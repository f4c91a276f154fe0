"""The refinement critic's rules: which phrase for which stopped step, and for which kind of
failure."""

from __future__ import annotations

import pytest

from clients.bench.attribution import Attribution
from clients.bench.critic import execution_phrase, rule_critic
from common.contracts.messages import RunDetail, RunInfo
from tests.support import samples


@pytest.mark.parametrize(
    ("reason", "phrase"),
    [
        ("step 14 lower_letter_block_b timed out", "release higher"),
        ("step 29 move_toy_block_over_pink_container timed out", "more clearance"),
        ("step 3 sweep_trash_1_to_dustpan_lip timed out", "slower"),
        ("step 6 pour_into_box aborted: robot clamped: force 30.3 > 30.0 N", "slower"),
        ("robot sim0 stopped answering", "slower"),
    ],
)
def test_the_stopped_step_picks_the_phrase(reason, phrase):
    assert execution_phrase(reason) == phrase


def _detail():
    info = RunInfo(run_id="r1", request=samples.request(), created_at=samples.NOW)
    return RunDetail(run=info, artifacts=[], errors=[], feedback=[])


@pytest.mark.parametrize(
    ("attribution", "stage", "text"),
    [
        (Attribution("vision", "grounding failed", "error"), "grounding", None),
        (
            Attribution("vision", "ball off; ball in basket is false", "goal_not_reached"),
            "parameters",
            "slower",
        ),
        (
            Attribution("skill_generator", "no step; p is false", "goal_not_reached"),
            "parameters",
            "slower",
        ),
        (
            Attribution("vision", "ball off; step 3 lower_ball timed out", "execution"),
            "parameters",
            "release higher",
        ),
        (
            Attribution("execution", "step 2 lift_ball timed out", "execution"),
            "parameters",
            "more clearance",
        ),
    ],
)
def test_the_feedback_follows_the_kind_of_failure_wherever_the_blame_lies(attribution, stage, text):
    feedback = rule_critic("ball_basket", attribution, _detail(), None)
    assert feedback is not None and feedback.stage == stage
    assert feedback.text == text and feedback.retry == (text is None)
