"""Every controller kind: rotating the scene rotates its objective (frame independence)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from common.contracts.controllers import AxisAlign, ForceConstant, PosAlign
from common.lib.control.library import build_controller
from common.lib.geometry import rotation_about
from tests.common.lib.control.helpers import context, features_at, table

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

    def objectives(r: np.ndarray):
        entries = table(**{k: (tuple(r @ v), o) for k, (v, o) in base.items()})
        features = features_at(entries, tcp=r @ tcp, rotation=r @ tcp_rotation)
        wrench = np.concatenate((r @ [0.0, 1.0, 2.0], np.zeros(3)))
        ctx = context(features, wrench=wrench)
        return [build_controller(s, "x", features, 1.0).objective(ctx) for s in specs]

    for plain, turned in zip(objectives(np.eye(3)), objectives(q), strict=True):
        # The in-plane rows of a full alignment come from the task-frame rule, so compare the
        # error size and the command vector, which do not depend on the choice of rows.
        assert plain.error == pytest.approx(turned.error, abs=1e-9)
        command = plain.rows.T @ (plain.rates if plain.kind != "force" else plain.force_n)
        turned_command = turned.rows.T @ (
            turned.rates if turned.kind != "force" else turned.force_n
        )
        np.testing.assert_allclose(q @ command, turned_command, atol=1e-9)
