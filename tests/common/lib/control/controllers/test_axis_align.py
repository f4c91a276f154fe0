"""AxisAlign: the signed angle about an axis, full alignment, its listing line."""

from __future__ import annotations

import math

import numpy as np
import pytest

from common.contracts.errors import ValidationFailedError
from common.lib.control.controllers.axis_align import AxisAlign, AxisAlignController
from common.lib.control.controllers.kind import PlanContext
from common.lib.geometry import arrays_to_pose, rotation_about
from tests.common.lib.control.helpers import DOWN, context, features_at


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


def test_axis_align_lists_full_alignment_or_its_angle_in_degrees():
    assert AxisAlign(control="eef_z", reference="-world_z").listing(str) == (
        "AxisAlign(eef_z → -world_z, full alignment)"
    )
    spec = AxisAlign(control="eef_y", reference="world_x", about="world_z", angle=math.pi / 6)
    assert spec.listing(str) == "AxisAlign(eef_y → world_x, about world_z, angle 30.0°)"


def test_full_alignment_keeps_no_angle():
    spec = AxisAlign(control="eef_z", reference="-world_z", angle=0.2)
    with pytest.raises(ValidationFailedError, match="angle must be 0"):
        AxisAlignController(spec, "1:AxisAlign", features_at({}))


def test_an_alignment_plans_the_assumed_turn():
    features = features_at({})
    spec = AxisAlign(control="eef_z", reference="-world_z")
    controller = AxisAlignController(spec, "1", features)
    hint = spec.plan(controller, PlanContext(features, True, 0.15, 0.8))
    assert hint.turn_rad == 0.8 and hint.targets.size == 0 and hint.end is None
