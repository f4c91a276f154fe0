"""The feature kinds (common.lib.control.features): registry, roles, derive rules, listing."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.errors import SchemaError, ValidationFailedError
from common.contracts.features import parse_feature
from common.lib.control.features import FEATURES, GRAMMAR, KINDS, feature_kind
from common.lib.geometry import arrays_to_pose
from tests.common.lib.control.helpers import DOWN, features_at, table

f = parse_feature

TABLE_I = (
    "eef_tcp",
    "object_keypoint",
    "eef_axis",
    "world_axis",
    "surface_normal",
    "edge_tangent",
    "along",
    "crossprod",
    "negated",
)
EXAMPLES = {
    "eef_tcp": "eef_tcp",
    "object_keypoint": "cup_rim_center",
    "eef_axis": "eef_y",
    "world_axis": "world_x",
    "surface_normal": "surface_normal(cup_rim_center)",
    "edge_tangent": "edge_tangent(cup_rim_center)",
    "along": "along(cup_rim_center,eef_tcp)",
    "crossprod": "crossprod(world_z,eef_x)",
    "negated": "-world_z",
}
ROLES = {
    "robot": {"eef_tcp", "eef_axis"},
    "fixed": {"world_axis"},
    "grounded": {"object_keypoint", "surface_normal", "edge_tangent"},
    "derived": {"along", "crossprod", "negated"},
}


def test_every_kind_of_table_one_is_registered_in_order():
    assert [kind.kind_name() for kind in KINDS if kind.kind_name() in TABLE_I] == list(TABLE_I)
    assert list(FEATURES) == [kind.kind_name() for kind in KINDS]
    with pytest.raises(SchemaError, match=r"unknown feature kind 'frobnicate'; valid: along"):
        feature_kind("frobnicate")


@pytest.mark.parametrize("name", TABLE_I)
def test_each_kind_parses_to_itself_with_its_role(name):
    kind = FEATURES[name]
    feature = parse_feature(EXAMPLES[kind.kind_name()])
    assert type(feature) is kind and str(feature) == EXAMPLES[kind.kind_name()]
    assert kind.kind_name() in ROLES[feature.role]
    assert kind.grammar() in GRAMMAR
    assert kind.prompt.text.startswith("`") and kind.prompt.meaning


def test_the_robot_moves_robot_features_attached_ones_and_what_derives_from_them():
    features = features_at(table(cup_rim_center=((0.5, 0.0, 0.1), "cup")))
    moving = {name: features.moves_with_robot(f(text)) for name, text in EXAMPLES.items()}
    assert moving == {
        "eef_tcp": True,
        "object_keypoint": False,
        "eef_axis": True,
        "world_axis": False,
        "surface_normal": False,
        "edge_tangent": False,
        "along": True,  # its end is the TCP
        "crossprod": True,  # eef_x
        "negated": False,
    }
    features.attach("cup")
    assert features.moves_with_robot(f("cup_rim_center"))


def test_derived_kinds_are_strict_at_compile_time():
    point = np.array([0.5, 0.0, 0.1])
    with pytest.raises(ValidationFailedError, match=r"0\.50 mm apart"):
        f("along(a_b,c_d)").derive(point, point + np.array([0.0005, 0.0, 0.0]))
    with pytest.raises(ValidationFailedError, match="parallel"):
        f("crossprod(world_z,-world_z)").derive(np.eye(3)[2], -np.eye(3)[2])
    np.testing.assert_allclose(f("-world_z").derive(np.eye(3)[2]), [0.0, 0.0, -1.0])


def test_derived_kinds_keep_their_last_direction_at_run_time():
    entries = table(a_b=((0.4, 0.0, 0.3), None))
    along = f("along(a_b,eef_tcp)")
    features = features_at(entries, tcp=(0.5, 0.0, 0.3))
    np.testing.assert_allclose(features.axis(along), [1.0, 0.0, 0.0])
    features.update(arrays_to_pose(np.array([0.4, 0.0, 0.3]), DOWN))  # inputs coincide
    np.testing.assert_allclose(features.axis(along), [1.0, 0.0, 0.0])
    with pytest.raises(ValidationFailedError, match="degenerate"):
        features_at(entries, tcp=(0.4, 0.0, 0.3)).axis(along)  # and no earlier value


@pytest.mark.parametrize(
    ("text", "value", "listing"),
    [
        ("eef_tcp", None, "from the robot state"),
        ("world_z", None, "fixed base axis"),
        ("cup_rim_center", (0.5, 0.0, 0.1), "(0.500, 0.000, 0.100) m"),
        ("surface_normal(cup_rim_center)", (0.0, 0.0, 1.0), "(0.000, 0.000, 1.000)"),
        ("along(cup_rim_center,eef_tcp)", None, "derived every tick"),
        ("-world_z", (0.0, 0.0, -1.0), "(0.000, 0.000, -1.000)"),
    ],
)
def test_each_role_lists_its_value(text, value, listing):
    assert f(text).listing(value) == listing
