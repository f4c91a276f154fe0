"""PosDMPSpiral: the spiral lies in the plane, same shape for every axis; its checks."""

from __future__ import annotations

import numpy as np
import pytest

from common.lib.control.controllers.kind import PlanContext
from common.lib.control.controllers.pos_dmp_spiral import (
    PosDMPSpiral,
    PosDMPSpiralController,
)
from common.lib.control.frames import task_frame
from tests.common.lib.control.helpers import context, features_at, table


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


def test_a_spiral_plans_its_path_as_targets_with_its_peak_speed():
    entries = table(board_surface_center=((0.5, 0.0, 0.1), "board"))
    features = features_at(entries, tcp=(0.5, 0.0, 0.1))
    spec = PosDMPSpiral(center="board_surface_center", axis="world_z", radius=0.05)
    controller = PosDMPSpiralController(spec, "1", features, duration_s=1.0)
    hint = spec.plan(controller, PlanContext(features, True, 0.15, 0.8))
    np.testing.assert_allclose(hint.targets, controller.path())
    assert hint.path_m > 2 * np.pi * 0.05  # three turns out to the radius
    assert hint.peak_speed_mps > 0.0 and hint.end is None
    assert spec.listing(str) == (
        "PosDMPSpiral(eef_tcp around board_surface_center, plane ⟂ world_z, radius 0.050 m)"
    )


def test_a_spiral_needs_a_positive_radius():
    bad = PosDMPSpiral(center="board_surface_center", axis="world_z", radius=-0.01)
    assert bad.check() == "radius must be > 0 m, got -0.01"
    assert bad.model_copy(update={"radius": 0.02}).check() is None
