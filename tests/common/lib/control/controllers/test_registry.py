"""The controller registry: every kind once, in Table II order, complete records."""

from __future__ import annotations

import pytest
from pydantic import TypeAdapter

from common.contracts.errors import SchemaError, ValidationFailedError
from common.lib.control.controllers import (
    CONTROLLER_TYPES,
    CONTROLLERS,
    KINDS,
    Controller,
    controller_kind,
)
from common.lib.control.library import build_controller
from tests.common.lib.control.helpers import features_at

TABLE_II = (
    "PosAlign",
    "PosWaypoint",
    "AxisAlign",
    "AxisWaypoint",
    "ForceConstant",
    "GripperControl",
    "PosDMPSpiral",
    "PosDMPLetter",
)


def test_every_controller_of_table_two_is_registered_in_order():
    assert [name for name in CONTROLLER_TYPES if name in TABLE_II] == list(TABLE_II)
    assert [kind.type_name() for kind in KINDS] == list(CONTROLLER_TYPES) == list(CONTROLLERS)


def test_an_unknown_type_lists_the_valid_ones():
    with pytest.raises(SchemaError, match=r"unknown controller type 'Frobnicate'; valid: Axis"):
        controller_kind("Frobnicate")


@pytest.mark.parametrize("kind", KINDS, ids=lambda kind: kind.type_name())
def test_each_record_is_complete(kind):
    assert kind.prompt and kind.signature().startswith(f"{kind.type_name()}(")
    assert set(kind.quantities) <= set(kind.field_names()), "quantities name real fields"
    for name in kind.field_names():
        assert kind.model_fields[name].description, f"{kind.type_name()}.{name} has no description"


def test_the_union_discriminates_every_type():
    adapter = TypeAdapter(Controller)
    spec = adapter.validate_python({"type": "ForceConstant", "axis": "world_z", "force": 2})
    assert type(spec) is CONTROLLERS["ForceConstant"]
    assert set(adapter.json_schema()["discriminator"]["mapping"]) == set(CONTROLLER_TYPES)


def test_an_ungrounded_controller_is_not_built():
    spec = CONTROLLERS["ForceConstant"](axis="world_z", force="$press")
    with pytest.raises(ValidationFailedError, match=r"placeholders press are not assigned"):
        build_controller(spec, "1:ForceConstant", features_at({}), 1.0)
