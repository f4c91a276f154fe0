"""ForceConstant: the reaction sign of the wrist sensor, its plan facts."""

from __future__ import annotations

import numpy as np
import pytest

from common.lib.control.controllers.force_constant import (
    ForceConstant,
    ForceConstantController,
)
from common.lib.control.controllers.kind import PlanContext
from tests.common.lib.control.helpers import context, features_at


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


def test_force_constant_lists_newtons_and_plans_the_push_size():
    features = features_at({})
    spec = ForceConstant(axis="-world_z", force=-5.0)
    assert spec.listing(str) == "ForceConstant(along -world_z, -5.0 N)"
    controller = ForceConstantController(spec, "1", features)
    assert spec.plan(controller, PlanContext(features, True, 0.15, 0.8)).force_n == 5.0
