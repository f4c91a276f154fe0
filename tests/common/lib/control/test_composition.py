"""Strict-priority composition (common.lib.control.composition)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from common.lib.control.composition import (
    DAMPING_BAND,
    RANK_TOLERANCE,
    compose,
    force_subspace,
    limit_twist,
)
from common.lib.control.objective import Objective
from tests.support.strategies import unit_vectors

unit = unit_vectors(min_norm=0.2)
rate = st.floats(-0.5, 0.5)


@st.composite
def objective(draw, kind=None, arms=True):
    kind = kind or draw(st.sampled_from(["translational", "rotational"]))
    k = draw(st.integers(1, 3))
    rows = np.array([draw(unit) for _ in range(k)])
    rates = np.array([draw(rate) for _ in range(k)])
    arm = (
        np.array(draw(st.tuples(*[st.floats(-0.2, 0.2)] * 3)))
        if kind == "translational" and arms
        else np.zeros(3)
    )
    return Objective(label="o", kind=kind, rows=rows, rates=rates, errors=rates, lever_arm=arm)


def achieved(command, o: Objective) -> np.ndarray:
    if o.kind == "rotational":
        return o.rows @ command.angular_radps
    return o.rows @ (command.linear_mps + np.cross(command.angular_radps, o.lever_arm))


def assert_higher_rates_kept(high: list[Objective], low: list[Objective]) -> None:
    # Rows within RANK_TOLERANCE of a higher span count as dependent; the lower objectives
    # may then move the higher ones by at most that much per m/s (the numerical tolerance).
    alone = compose(high)
    together = compose(high + low)
    for o in high:
        np.testing.assert_allclose(achieved(together, o), achieved(alone, o), atol=RANK_TOLERANCE)


@settings(max_examples=300, deadline=None)
@given(
    st.lists(objective(arms=False), min_size=1, max_size=4),
    st.lists(objective(arms=False), min_size=1, max_size=4),
)
def test_a_lower_priority_objective_never_changes_a_higher_ones_rate(high, low):
    assert_higher_rates_kept(high, low)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(objective(), min_size=1, max_size=4),
    st.lists(objective("translational"), min_size=1, max_size=3),
)
def test_with_lever_arms_lower_translational_objectives_change_nothing_above(high, low):
    assert_higher_rates_kept(high, low)


@settings(max_examples=200, deadline=None)
@given(
    objective("translational"),
    st.lists(objective("rotational"), min_size=1, max_size=3),
)
def test_a_point_off_the_tcp_keeps_its_rate_while_lower_objectives_turn_the_tool(tip, turns):
    # Rotation is solved first (DESIGN §6); the lever arm term keeps the tip on its rate.
    if np.linalg.svd(tip.rows, compute_uv=False).min() < DAMPING_BAND:
        return  # nearly dependent rows are damped on purpose
    np.testing.assert_allclose(
        achieved(compose([tip, *turns]), tip), achieved(compose([tip]), tip), atol=1e-8
    )


@settings(max_examples=200, deadline=None)
@given(st.lists(objective("translational"), min_size=1, max_size=3))
def test_the_highest_objective_is_met_exactly_when_it_is_well_conditioned(objectives):
    first = objectives[0]
    if np.linalg.svd(first.rows, compute_uv=False).min() < DAMPING_BAND:
        return  # nearly dependent rows are damped on purpose
    command = compose(objectives)
    np.testing.assert_allclose(achieved(command, first), first.rates, atol=1e-9)


def test_a_conflict_resolves_to_the_higher_priority():
    up = Objective(
        label="a", kind="translational", rows=np.array([[0, 0, 1.0]]), rates=np.array([0.1])
    )
    down = Objective(
        label="b", kind="translational", rows=np.array([[0, 0, 1.0]]), rates=np.array([-0.2])
    )
    np.testing.assert_allclose(compose([up, down]).linear_mps, [0, 0, 0.1])
    np.testing.assert_allclose(compose([down, up]).linear_mps, [0, 0, -0.2])


def test_partial_conflicts_keep_the_lower_objective_in_what_is_left():
    diagonal = np.array([[1.0, 1.0, 0.0]]) / np.sqrt(2)
    high = Objective(
        label="a", kind="translational", rows=np.array([[1.0, 0, 0]]), rates=np.array([0.1])
    )
    low = Objective(label="b", kind="translational", rows=diagonal, rates=np.array([0.0]))
    v = compose([high, low]).linear_mps
    assert v[0] == pytest.approx(0.1)
    assert diagonal[0] @ v == pytest.approx(0.0, abs=1e-12)  # y compensates


def test_unclaimed_directions_are_held_still():
    only_x = Objective(
        label="a", kind="translational", rows=np.array([[1.0, 0, 0]]), rates=np.array([0.2])
    )
    command = compose([only_x])
    np.testing.assert_allclose(command.linear_mps, [0.2, 0, 0])
    np.testing.assert_allclose(command.angular_radps, 0.0)
    np.testing.assert_allclose(command.translational_free, np.diag([0, 1.0, 1.0]), atol=1e-12)
    np.testing.assert_allclose(command.rotational_free, np.eye(3))


def test_force_rows_take_their_direction_out_of_motion_control():
    press = Objective(
        label="f", kind="force", rows=np.array([[0, 0, -1.0]]), force_n=np.array([5.0])
    )
    move = Objective(
        label="m", kind="translational", rows=np.eye(3), rates=np.array([0.1, 0.0, -0.3])
    )
    command = compose([move, press])  # even listed after the motion, force wins its axis
    np.testing.assert_allclose(command.linear_mps, [0.1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(command.force_directions, [[0, 0, -1]])
    np.testing.assert_allclose(command.force_n, [5.0])


def test_force_rows_are_orthonormalised_and_keep_every_accepted_row_satisfied():
    a = np.array([0.0, 0.0, -1.0])
    b = np.array([1.0, 0.0, -1.0]) / np.sqrt(2)
    rows = [
        Objective(label="f1", kind="force", rows=a[None], force_n=np.array([5.0])),
        Objective(label="f2", kind="force", rows=b[None], force_n=np.array([2.0])),
        Objective(label="f3", kind="force", rows=a[None], force_n=np.array([9.0])),  # dropped
    ]
    directions, pushes = force_subspace(rows)
    np.testing.assert_allclose(directions @ directions.T, np.eye(2), atol=1e-12)
    force = directions.T @ pushes
    assert a @ force == pytest.approx(5.0)
    assert b @ force == pytest.approx(2.0)


def test_a_held_tool_tip_tracks_while_the_tool_turns():
    turn = Objective(
        label="r", kind="rotational", rows=np.array([[0, 0, 1.0]]), rates=np.array([1.0])
    )
    tip = Objective(
        label="t",
        kind="translational",
        rows=np.eye(3),
        rates=np.zeros(3),
        lever_arm=np.array([0.1, 0.0, 0.0]),
    )
    command = compose([turn, tip])
    np.testing.assert_allclose(command.angular_radps, [0, 0, 1.0])
    np.testing.assert_allclose(command.linear_mps, [0.0, -0.1, 0.0], atol=1e-12)  # v = -ω × r
    np.testing.assert_allclose(achieved(command, tip), 0.0, atol=1e-12)


def test_the_highest_gripper_action_wins():
    close = Objective(label="g1", kind="gripper", gripper="close")
    open_ = Objective(label="g2", kind="gripper", gripper="open")
    idle = Objective(label="g0", kind="gripper")
    assert compose([idle, close, open_]).gripper == "close"
    assert compose([idle]).gripper is None


def test_nearly_dependent_rows_are_damped_not_blown_up():
    x = np.array([1.0, 0.0, 0.0])
    almost_x = np.array([1.0, 1e-3, 0.0]) / np.linalg.norm([1.0, 1e-3, 0.0])
    high = Objective(
        label="a", kind="translational", rows=np.array([x, almost_x]), rates=np.array([0.0, 0.1])
    )
    command = compose([high])
    assert np.linalg.norm(command.linear_mps) < 0.1


def test_limit_twist_keeps_the_direction():
    fast = Objective(
        label="a", kind="translational", rows=np.eye(3), rates=np.array([0.3, 0.4, 0.0])
    )
    turn = Objective(label="r", kind="rotational", rows=np.eye(3), rates=np.array([0, 0, 3.0]))
    command = limit_twist(compose([fast, turn]), 0.25, 1.0)
    np.testing.assert_allclose(command.linear_mps, [0.15, 0.2, 0.0])
    np.testing.assert_allclose(command.angular_radps, [0.0, 0.0, 1.0])
