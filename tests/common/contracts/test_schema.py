"""Schemas: msgpack round trip of every model, JSON Schema export, textual features,
invalid controller combinations."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydantic import TypeAdapter, ValidationError

from common.contracts import codec
from common.contracts.controllers import Controller
from common.contracts.errors import SchemaError
from common.contracts.features import parse_axis, parse_feature, parse_keypoint
from common.contracts.registry import MODELS
from common.contracts.skill import LiftedSkill
from common.lib.control.features import KINDS
from common.lib.control.features.base import Function
from tests.support.samples import all_samples

SAMPLES = all_samples()
FUNCTIONS = sorted(kind.kind_name() for kind in KINDS if isinstance(kind.syntax, Function))
"""The feature functions (today along, crossprod, edge_tangent, surface_normal)."""


@pytest.mark.parametrize("name", sorted(MODELS))
def test_every_model_round_trips_through_msgpack(name):
    original = SAMPLES[name]
    payload, encoding = codec.encode(original)
    assert encoding == f"application/msgpack;gta2.{name}/1"
    decoded = codec.decode(payload, encoding)
    assert type(decoded) is type(original)
    assert decoded == original


def test_images_travel_as_typed_binary_not_lists():
    observation = SAMPLES["Observation"]
    payload, _ = codec.encode(observation)
    # an int list of the RGB image alone would be ≥ 3 bytes per entry plus framing
    assert (
        len(payload)
        < observation.rgb.nbytes
        + observation.depth_m.nbytes
        + observation.segmentation.nbytes
        + 4096
    )
    decoded = codec.decode(payload, codec.encoding_for(type(observation)))
    assert decoded.depth_m.dtype == np.float32 and decoded.rgb.dtype == np.uint8
    assert np.array_equal(decoded.segmentation, observation.segmentation)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_every_model_exports_a_json_schema(name):
    schema = MODELS[name].model_json_schema()
    assert json.loads(json.dumps(schema))["type"] == "object"


def test_json_round_trip_of_a_lifted_skill_keeps_textual_features():
    skill = SAMPLES["LiftedSkill"]
    text = skill.model_dump_json()
    assert '"reference":"ball_body_center"' in text
    assert '"axis":"-surface_normal(board_surface_center)"' in text
    assert LiftedSkill.model_validate_json(text) == skill


keypoint_words = st.from_regex(r"[a-z][a-z0-9]{0,5}", fullmatch=True)
keypoint_names = (
    st.lists(keypoint_words, min_size=2, max_size=4)
    .map("_".join)
    .filter(lambda n: not n.startswith(("eef_", "world_")))
)
keypoints = st.one_of(st.just("eef_tcp"), keypoint_names)
base_axes = st.sampled_from(["eef_x", "eef_y", "eef_z", "world_x", "world_y", "world_z"])


def axes_of(children):
    return st.one_of(
        keypoints.map(lambda k: f"surface_normal({k})"),
        keypoints.map(lambda k: f"edge_tangent({k})"),
        st.tuples(keypoints, keypoints).map(lambda p: f"along({p[0]},{p[1]})"),
        st.tuples(children, children).map(lambda p: f"crossprod({p[0]},{p[1]})"),
        children.filter(lambda a: not a.startswith("-")).map(lambda a: f"-{a}"),
    )


axes = st.recursive(base_axes, axes_of, max_leaves=4)


@given(st.one_of(keypoints, axes))
def test_textual_features_round_trip(text):
    feature = parse_feature(text)
    assert str(feature) == text
    assert parse_feature(str(feature)) == feature


def test_textual_forms_are_forgiving_about_case_and_spaces():
    assert (
        str(parse_feature(" Along( eef_tcp , Ball_body_center ) "))
        == "along(eef_tcp,ball_body_center)"
    )
    assert str(parse_keypoint("red scribble surface center")) == "red_scribble_surface_center"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("surface_normal(world_z)", "is an axis, but a keypoint is required"),
        ("frobnicate(ball_body_center)", "valid: " + ", ".join(FUNCTIONS)),
        ("eef_w", "valid: eef_tcp, eef_x, eef_y, eef_z"),
        ("along(ball_body_center)", "along takes 2 argument(s), got 1"),
        ("crossprod(world_z,world_x", "must end with ')'"),
        ("crossprod(world_z,-(world_x))", "cannot parse feature"),
    ],
)
def test_bad_feature_text_is_explained(text, message):
    with pytest.raises(SchemaError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse_feature(text)


def test_a_keypoint_where_an_axis_belongs_suggests_a_fix():
    with pytest.raises(SchemaError, match=r"surface_normal\(ball_body_center\)"):
        parse_axis("ball_body_center")


CONTROLLER = TypeAdapter(Controller)


@pytest.mark.parametrize(
    ("payload", "field"),
    [
        ({"type": "PosAlign", "control": "eef_tcp", "reference": "world_z"}, "reference"),
        (
            {
                "type": "PosAlign",
                "control": "eef_tcp",
                "reference": "ball_body_center",
                "axis": "world_z",
                "offset": [0, 0, 0.1],
            },
            "offset",
        ),
        (
            {
                "type": "PosAlign",
                "control": "eef_tcp",
                "reference": "ball_body_center",
                "offset": 0.1,
            },
            "offset",
        ),
        (
            {
                "type": "PosWaypoint",
                "control": "eef_tcp",
                "reference": "ball_body_center",
                "axis": "world_z",
                "offsets": [],
            },
            "offsets",
        ),
        ({"type": "AxisAlign", "control": "eef_tcp", "reference": "world_z"}, "control"),
        ({"type": "ForceConstant", "axis": "world_z"}, "force"),
        ({"type": "ForceConstant", "axis": "world_z", "force": "five"}, "force"),
        ({"type": "GripperControl", "state": "open", "time": 1.5}, "time"),
        ({"type": "GripperControl", "state": "ajar"}, "state"),
        ({"type": "PosDMPSpiral", "center": "board_surface_center", "axis": "world_z"}, "radius"),
        (
            {
                "type": "PosDMPLetter",
                "origin": "board_surface_center",
                "axis": "world_z",
                "letter": "AB",
            },
            "letter",
        ),
        ({"type": "ForceConstant", "axis": "world_z", "force": 3, "radius": 1}, "radius"),
    ],
)
def test_invalid_controller_fields_are_rejected_naming_the_field(payload, field):
    with pytest.raises(ValidationError) as info:
        CONTROLLER.validate_python(payload)
    assert field in str(info.value)


def test_unknown_controller_type_lists_the_library():
    with pytest.raises(ValidationError) as info:
        CONTROLLER.validate_python({"type": "PosTeleport"})
    assert "PosAlign" in str(info.value) and "PosDMPLetter" in str(info.value)


def test_undeclared_placeholders_are_named():
    data = SAMPLES["LiftedSkill"].model_dump(mode="json")
    data["parameters"] = data["parameters"][:1]
    with pytest.raises(ValidationError, match=r"\$approach_time, \$force"):
        LiftedSkill.model_validate(data)


@pytest.mark.parametrize(
    ("payload", "encoding", "message"),
    [
        (b"\xc1\xff garbage", "application/msgpack;gta2.TaskRequest/1", "not valid msgpack"),
        (
            codec.encode(SAMPLES["Empty"])[0],
            "application/msgpack;gta2.TaskRequest/1",
            "invalid TaskRequest payload",
        ),
        (b"\x80", "application/msgpack;gta2.TaskRequest/7", "version 7 is not supported"),
        (b"\x80", "application/msgpack;gta2.Teleport/1", "unknown schema 'Teleport'"),
        (b"{}", "application/json", "unsupported encoding"),
    ],
)
def test_decode_names_the_problem(payload, encoding, message):
    with pytest.raises(SchemaError, match=message):
        codec.decode(payload, encoding)


def test_decode_rejects_oversize_payloads():
    payload, encoding = codec.encode(SAMPLES["Observation"])
    with pytest.raises(SchemaError, match="exceeds the limit of 1000 bytes"):
        codec.decode(payload, encoding, max_bytes=1000)
