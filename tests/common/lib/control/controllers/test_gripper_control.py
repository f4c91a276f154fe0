"""GripperControl: firing time, settling of the fingers, an opening stopped short, its
listing line."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from common.lib.control.controllers.gripper_control import (
    GripperControl,
    GripperController,
)
from common.lib.control.controllers.kind import PlanContext, evaluated_last
from tests.common.lib.control.helpers import context, features_at


def test_gripper_fires_at_its_normalised_time_and_waits_for_the_fingers():
    features = features_at({})
    controller = GripperController(
        GripperControl(state="close", time=0.5), "1:GripperControl", features
    )
    assert controller.objective(context(features, 0.98)).gripper is None  # τ = 0.49
    # closing at 4 mm per 20 ms tick from 85 mm until it blocks on a 50 mm object, where the
    # fingers chatter by ±0.5 mm
    widths = [
        max(0.085 - 0.004 * i, 0.05) + (0.0005 * (-1) ** i if i > 9 else 0.0) for i in range(40)
    ]
    done = []
    for i, width in enumerate(widths):
        objective = controller.objective(context(features, 1.0 + 0.02 * i, gripper_width_m=width))
        assert objective.gripper == "close"
        done.append(objective.done)
    first = done.index(True)
    assert 9 + 5 <= first <= 9 + 25  # blocked at tick 9, then still (filtered) for ≥ 0.1 s
    assert all(done[first:])  # the chatter does not count as moving


def test_a_gripper_that_does_not_move_still_waits_the_settle_time():
    features = features_at({})
    controller = GripperController(GripperControl(state="open", time=0.0), "1:G", features)
    assert controller.objective(context(features, 0.0, gripper_width_m=0.085)).gripper == "open"
    assert not controller.objective(context(features, 0.2, gripper_width_m=0.085)).done
    assert controller.objective(context(features, 0.3, gripper_width_m=0.085)).done


def test_gripper_at_time_one_waits_for_the_other_objectives():
    features = features_at({})
    controller = GripperController(GripperControl(state="open", time=1.0), "2:G", features)
    assert controller.objective(context(features, 5.0)).gripper is None
    assert controller.objective(context(features, 5.0, others_done=True)).gripper == "open"


def test_gripper_lists_when_it_acts_and_plans_its_action():
    features = features_at({})
    now = GripperControl(state="open", time=0.0)
    last = GripperControl(state="close", time=1.0)
    assert now.listing(str) == "GripperControl(open at t = 0.00)"
    assert last.listing(str) == "GripperControl(close once the others converge)"
    controller = GripperController(last, "1", features)
    assert evaluated_last(controller)
    assert last.plan(controller, PlanContext(features, True, 0.15, 0.8)).gripper == "close"


def test_an_opening_by_a_width_stops_that_much_wider_than_the_grasp():
    """Fired holding something 4.2 cm wide, an opening ``by`` 3 cm asks for the fingers
    7.2 cm apart; without ``by`` it opens all the way (no width)."""
    features = features_at({})
    short = GripperController(GripperControl(state="open", by=0.03), "1:G", features)
    objective = short.objective(context(features, 0.0, gripper_width_m=0.042))
    assert objective.gripper == "open"
    assert objective.gripper_width_m == pytest.approx(0.072)
    full = GripperController(GripperControl(state="open"), "1:G", features)
    assert full.objective(context(features, 0.0, gripper_width_m=0.042)).gripper_width_m is None
    assert GripperControl(state="open", by=0.03).listing(str) == (
        "GripperControl(open by 3.0 cm at t = 0.00)"
    )


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"state": "close", "by": 0.03}, "only an opening stops short"),
        ({"state": "open", "by": 30.0}, "at most 0.2 m"),
        ({"state": "open", "by": -0.01}, "more than 0"),
    ],
)
def test_a_wrong_opening_is_refused_with_what_is_wrong(fields, message):
    with pytest.raises(ValidationError, match=message):
        GripperControl(**fields)
