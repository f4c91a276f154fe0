"""Each Table II controller's error and direction against analytic values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from common.contracts.controllers import (
    AxisAlign,
    AxisWaypoint,
    ForceConstant,
    GripperControl,
    PosAlign,
    PosDMPLetter,
    PosDMPSpiral,
    PosWaypoint,
)
from common.lib.control.force import ForceConstantController
from common.lib.control.gripper import GripperController
from common.lib.control.orientation import AxisAlignController, AxisWaypointController
from common.lib.control.position import PosAlignController, PosWaypointController
from common.lib.control.shapes import PosDMPLetterController, PosDMPSpiralController
from common.lib.geometry import arrays_to_pose, rotation_about, task_frame
from tests.common.lib.control.helpers import DOWN, context, features_at, table

BALL = table(ball_body_center=((0.5, 0.1, 0.03), "ball"))


def test_pos_align_along_an_axis_drives_the_offset_with_a_saturated_rate():
    features = features_at(BALL, tcp=(0.4, 0.0, 0.3))
    spec = PosAlign(control="eef_tcp", reference="ball_body_center", axis="world_z", offset=0.1)
    objective = PosAlignController(spec, "1:PosAlign", features).objective(context(features))
    np.testing.assert_allclose(objective.rows, [[0, 0, 1]])
    np.testing.assert_allclose(objective.errors, [0.1 - 0.27])
    np.testing.assert_allclose(objective.rates, [-0.25])  # 4/s · -0.17 m clipped to 0.25 m/s
    assert objective.kind == "translational" and not objective.done
    near = features_at(BALL, tcp=(0.4, 0.0, 0.131))
    objective = PosAlignController(spec, "1:PosAlign", near).objective(context(near))
    np.testing.assert_allclose(objective.rates, [4.0 * -0.001], atol=1e-12)
    assert objective.done


def test_pos_align_without_axis_drives_all_three_rows_and_keeps_the_direction():
    features = features_at(BALL, tcp=(0.4, 0.0, 0.3))
    spec = PosAlign(control="eef_tcp", reference="ball_body_center", offset=(0.0, 0.0, 0.1))
    objective = PosAlignController(spec, "1:PosAlign", features).objective(context(features))
    error = np.array([0.1, 0.1, -0.17])
    np.testing.assert_allclose(objective.rows, np.eye(3))
    np.testing.assert_allclose(objective.errors, error)
    np.testing.assert_allclose(objective.rates, error / np.linalg.norm(error) * 0.25)


def test_a_held_control_point_reports_its_lever_arm():
    entries = {**table(eraser_bottom_center=((0.4, 0.0, 0.25), "eraser")), **BALL}
    features = features_at(entries, tcp=(0.4, 0.0, 0.3))
    features.attach("eraser")
    spec = PosAlign(control="eraser_bottom_center", reference="ball_body_center", axis="world_z")
    objective = PosAlignController(spec, "1:PosAlign", features).objective(context(features))
    np.testing.assert_allclose(objective.lever_arm, [0, 0, -0.05], atol=1e-12)
    np.testing.assert_allclose(objective.errors, [-(0.25 - 0.03)])


def test_a_reference_on_the_tcp_means_relative_to_the_step_start():
    features = features_at(BALL, tcp=(0.4, 0.0, 0.3))
    spec = PosAlign(control="eef_tcp", reference="eef_tcp", axis="world_z", offset=0.15)
    controller = PosAlignController(spec, "1:PosAlign", features)
    features.update(arrays_to_pose(np.array([0.4, 0.0, 0.4]), DOWN))
    np.testing.assert_allclose(controller.objective(context(features)).errors, [0.05])


def test_pos_waypoint_scalar_offsets_run_from_the_start_through_every_waypoint():
    features = features_at(BALL, tcp=(0.4, 0.0, 0.3))
    spec = PosWaypoint(
        control="eef_tcp", reference="ball_body_center", axis="world_z", offsets=[0.2, 0.1]
    )
    controller = PosWaypointController(spec, "1:PosWaypoint", features, duration_s=2.0)
    start = controller.objective(context(features, 0.0))
    np.testing.assert_allclose(start.errors, [0.0], atol=1e-12)
    np.testing.assert_allclose(start.rows, [[0, 0, 1]])
    samples = [controller.profile.sample(t)[0][0] for t in np.linspace(0, 2, 2001)]
    assert min(abs(s - 0.2) for s in samples) < 1e-3  # passes the first waypoint
    end = controller.objective(context(features, 2.0))
    np.testing.assert_allclose(end.errors, [0.1 - 0.27])
    assert not end.done
    np.testing.assert_allclose(controller.waypoints(features)[:, 2], [0.23, 0.13])


def test_pos_waypoint_vector_offsets_live_in_the_task_frame_of_the_axis():
    features = features_at(BALL, tcp=(0.4, 0.0, 0.3))
    spec = PosWaypoint(
        control="eef_tcp",
        reference="ball_body_center",
        axis="-world_x",
        offsets=[(0.1, 0.0, 0.0), (0.0, 0.0, 0.05)],
    )
    controller = PosWaypointController(spec, "1:PosWaypoint", features, duration_s=2.0)
    # task frame of -world_x: x = world_z, z = -world_x
    np.testing.assert_allclose(
        controller.waypoints(features), [[0.5, 0.1, 0.13], [0.45, 0.1, 0.03]], atol=1e-12
    )
    objective = controller.objective(context(features, 1.0))
    np.testing.assert_allclose(objective.rows, np.eye(3))
    assert np.linalg.norm(objective.rates) <= 0.25 + 1e-12


def test_axis_align_about_an_axis_turns_by_the_signed_angle():
    features = features_at({}, rotation=DOWN)  # eef_x = world_x
    spec = AxisAlign(control="eef_x", reference="world_x", about="world_z", angle=0.5)
    controller = AxisAlignController(spec, "1:AxisAlign", features)
    objective = controller.objective(context(features))
    np.testing.assert_allclose(objective.rows, [[0, 0, 1]])
    np.testing.assert_allclose(objective.errors, [0.5])
    np.testing.assert_allclose(objective.rates, [2.0])  # 4/s · 0.5 rad, at the 2 rad/s limit
    turned = rotation_about(np.array([0, 0, 1.0]), 0.3) @ DOWN
    features.update(arrays_to_pose(np.zeros(3), turned))
    np.testing.assert_allclose(controller.objective(context(features)).errors, [0.2], atol=1e-12)


def test_axis_align_full_alignment_rotates_the_control_axis_onto_the_reference():
    features = features_at({}, rotation=DOWN)  # eef_z = -world_z
    spec = AxisAlign(control="eef_z", reference="world_x")
    controller = AxisAlignController(spec, "1:AxisAlign", features)
    objective = controller.objective(context(features))
    assert objective.rows.shape == (2, 3)
    np.testing.assert_allclose(objective.rows @ [0, 0, -1.0], [0, 0], atol=1e-12)
    assert objective.error == pytest.approx(math.pi / 2)
    omega = objective.rows.T @ objective.rates
    turned = rotation_about(omega, 0.1) @ DOWN
    assert turned[:, 2] @ [1, 0, 0] > 0.09  # eef_z moved toward world_x


def test_axis_waypoint_follows_angles_beyond_a_half_turn():
    features = features_at({}, rotation=DOWN)
    spec = AxisWaypoint(control="eef_x", reference="world_x", about="world_z", angles=[2 * math.pi])
    controller = AxisWaypointController(spec, "1:AxisWaypoint", features, duration_s=6.0)
    rotation, dt = DOWN.copy(), 0.01
    for tick in range(700):
        objective = controller.objective(context(features, tick * dt, duration_s=6.0))
        assert abs(objective.rates[0]) <= 2.0
        rotation = rotation_about(np.array([0, 0, 1.0]), float(objective.rates[0]) * dt) @ rotation
        features.update(arrays_to_pose(np.zeros(3), rotation))
    final = controller.objective(context(features, 7.0, duration_s=6.0))
    assert final.done
    assert controller._unwrapped == pytest.approx(2 * math.pi, abs=0.03)


def test_force_constant_error_uses_the_reaction_sign_of_the_wrist_sensor():
    features = features_at({})
    spec = ForceConstant(axis="-world_z", force=5.0)
    controller = ForceConstantController(spec, "1:ForceConstant", features)
    free = controller.objective(context(features))
    np.testing.assert_allclose(free.rows, [[0, 0, -1]])
    np.testing.assert_allclose(free.force_n, [5.0])
    np.testing.assert_allclose(free.errors, [5.0])
    pressing = controller.objective(context(features, wrench=np.array([0, 0, 5.0, 0, 0, 0])))
    assert pressing.done and pressing.error == pytest.approx(0.0)
    flipped = ForceConstantController(
        ForceConstant(axis="world_z", force=-5.0), "1:ForceConstant", features
    ).objective(context(features))
    np.testing.assert_allclose(flipped.rows, [[0, 0, -1]])
    np.testing.assert_allclose(flipped.force_n, [5.0])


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


@pytest.mark.parametrize("axis", ["world_z", "-world_x", "crossprod(world_x,world_y)", "world_y"])
def test_spiral_lies_in_the_plane_and_is_the_same_shape_for_every_axis(axis):
    entries = table(board_surface_center=((0.5, 0.0, 0.1), "board"))
    features = features_at(entries, tcp=(0.5, 0.0, 0.1))
    spec = PosDMPSpiral(center="board_surface_center", axis=axis, radius=0.05)
    controller = PosDMPSpiralController(spec, "1:PosDMPSpiral", features, duration_s=6.0)
    normal = features.axis(spec.axis)
    relative = controller.path() - [0.5, 0.0, 0.1]
    np.testing.assert_allclose(relative @ normal, 0.0, atol=1e-12)
    local = relative @ task_frame(normal)[:, :2]
    radius = np.linalg.norm(local, axis=1)
    assert radius.max() == pytest.approx(0.05, rel=0.02)
    np.testing.assert_allclose(local[-1], [0.05, 0.0], atol=5e-4)  # ends on task x at r
    objective = controller.objective(context(features, 0.0))
    np.testing.assert_allclose(objective.rows, task_frame(normal)[:, :2].T)


def test_letter_is_written_upright_from_its_lower_left_origin():
    entries = table(paper_sheet_corner=((0.5, 0.1, 0.0), "paper"))
    features = features_at(entries, tcp=(0.55, 0.1, 0.0))  # at the top of the L
    spec = PosDMPLetter(origin="paper_sheet_corner", axis="world_z", letter="L", height=0.05)
    controller = PosDMPLetterController(spec, "1:PosDMPLetter", features, duration_s=4.0)
    path = controller.path()
    np.testing.assert_allclose(path[0], [0.55, 0.1, 0.0], atol=1e-9)  # up = +x
    np.testing.assert_allclose(path[-1], [0.5, 0.1 - 0.03, 0.0], atol=5e-4)  # right = -y
    assert np.min(np.linalg.norm(path - [0.5, 0.1, 0.0], axis=1)) < 1e-3  # the corner


rotations = st.tuples(
    st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1), st.floats(-math.pi, math.pi)
).filter(lambda v: np.linalg.norm(v[:3]) > 0.1)


@settings(max_examples=40, deadline=None)
@given(rotations)
def test_rotating_the_scene_rotates_every_objective(rotation_spec):
    q = rotation_about(np.array(rotation_spec[:3]), rotation_spec[3])
    base = {
        "cup_rim_center": (np.array([0.5, 0.1, 0.05]), "cup"),
        "surface_normal(cup_rim_center)": (np.array([0.0, 0.6, 0.8]), "cup"),
        "edge_tangent(cup_rim_center)": (np.array([1.0, 0.0, 0.0]), "cup"),
    }
    tcp, tcp_rotation = np.array([0.4, -0.1, 0.3]), rotation_about(np.array([0.3, 1, 0]), 2.5)
    specs = [
        PosAlign(
            control="eef_tcp",
            reference="cup_rim_center",
            axis="surface_normal(cup_rim_center)",
            offset=0.1,
        ),
        AxisAlign(
            control="eef_z",
            reference="surface_normal(cup_rim_center)",
            about="edge_tangent(cup_rim_center)",
            angle=0.3,
        ),
        AxisAlign(control="eef_y", reference="edge_tangent(cup_rim_center)"),
        ForceConstant(axis="-surface_normal(cup_rim_center)", force=4.0),
    ]
    builders = [PosAlignController, AxisAlignController, AxisAlignController]
    builders.append(ForceConstantController)

    def objectives(r: np.ndarray):
        entries = table(**{k: (tuple(r @ v), o) for k, (v, o) in base.items()})
        features = features_at(entries, tcp=r @ tcp, rotation=r @ tcp_rotation)
        wrench = np.concatenate((r @ [0.0, 1.0, 2.0], np.zeros(3)))
        ctx = context(features, wrench=wrench)
        return [b(s, "x", features).objective(ctx) for b, s in zip(builders, specs, strict=True)]

    for plain, turned in zip(objectives(np.eye(3)), objectives(q), strict=True):
        # The in-plane rows of a full alignment come from the task-frame rule, so compare the
        # error size and the command vector, which do not depend on the choice of rows.
        assert plain.error == pytest.approx(turned.error, abs=1e-9)
        command = plain.rows.T @ (plain.rates if plain.kind != "force" else plain.force_n)
        turned_command = turned.rows.T @ (
            turned.rates if turned.kind != "force" else turned.force_n
        )
        np.testing.assert_allclose(q @ command, turned_command, atol=1e-9)
