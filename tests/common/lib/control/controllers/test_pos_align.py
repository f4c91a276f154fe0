"""PosAlign: its objective against analytic values, its listing line and plan facts."""

from __future__ import annotations

import numpy as np

from common.lib.control.controllers.kind import PlanContext
from common.lib.control.controllers.pos_align import PosAlign, PosAlignController
from common.lib.geometry import arrays_to_pose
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


def context_for(features, tcp_known=True):
    return PlanContext(features, tcp_known, unknown_path_m=0.15, assumed_turn_rad=0.8)


def test_pos_align_lists_its_relation_axis_and_offset():
    spec = PosAlign(control="eef_tcp", reference="ball_body_center", axis="world_z", offset=0.1)
    assert spec.listing(str) == (
        "PosAlign(eef_tcp → ball_body_center, along world_z, offset 0.100 m)"
    )
    full = PosAlign(control="eef_tcp", reference="ball_body_center", offset=(0.0, 0.0, 0.1))
    assert full.listing(str) == (
        "PosAlign(eef_tcp → ball_body_center, offset (0.000, 0.000, 0.100) m)"
    )


def test_pos_align_plans_its_target_and_moves_along_its_axis_only():
    features = features_at(BALL, tcp=(0.4, 0.0, 0.3))
    spec = PosAlign(control="eef_tcp", reference="ball_body_center", axis="world_z", offset=0.1)
    hint = spec.plan(PosAlignController(spec, "1", features), context_for(features))
    np.testing.assert_allclose(hint.targets, [[0.5, 0.1, 0.13]])
    np.testing.assert_allclose(hint.reached(np.array([0.4, 0.0, 0.3])), [0.4, 0.0, 0.13])


def test_a_target_relative_to_the_unknown_tcp_is_not_checked():
    features = features_at(BALL)
    spec = PosAlign(control="eef_tcp", reference="eef_tcp", axis="world_z", offset=0.1)
    controller = PosAlignController(spec, "1", features)
    assert spec.plan(controller, context_for(features, tcp_known=False)).targets.size == 0
    assert spec.plan(controller, context_for(features)).targets.shape == (1, 3)
