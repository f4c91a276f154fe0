"""GripperControl: firing time, settling of the fingers, its listing line."""

from __future__ import annotations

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
