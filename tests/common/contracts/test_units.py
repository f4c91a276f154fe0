"""Parameter units → SI (common.contracts.units)."""

from __future__ import annotations

import math

import pytest

from common.contracts.errors import ValidationFailedError
from common.contracts.skill import ParameterValue
from common.contracts.units import SI_UNITS, UNIT_FACTORS, split_unit, to_si


def pv(value, unit):
    return ParameterValue(value=value, unit=unit)


@pytest.mark.parametrize(
    ("value", "unit", "quantity", "expected"),
    [
        (10, "cm", "length", 0.1),
        (25, "mm", "length", 0.025),
        (0.2, "m", "length", 0.2),
        (5, "N", "force", 5.0),
        (90, "deg", "angle", math.pi / 2),
        (1.5, "rad", "angle", 1.5),
        (500, "ms", "time", 0.5),
        (2, "s", "time", 2.0),
        (5, "cm/s", "speed", 0.05),
        (100, "mm/s", "speed", 0.1),
        (50, "%", "fraction", 0.5),
        (0.25, "1", "fraction", 0.25),
        (3, "1", "count", 3.0),
        (4, " cm ", "length", 0.04),
    ],
)
def test_scalar_units_convert_to_si(value, unit, quantity, expected):
    assert to_si(pv(value, unit), quantity, "scalar", "$x") == pytest.approx(expected)


def test_vectors_and_lists_convert_elementwise():
    assert to_si(pv([0, 0, 10], "cm"), "length", "vector3", "$v") == pytest.approx((0, 0, 0.1))
    assert to_si(pv([90, 180], "deg"), "angle", "scalar_list", "$a") == pytest.approx(
        [math.pi / 2, math.pi]
    )
    vectors = to_si(pv([[0, 0, 10], [1, 0, 0]], "cm"), "length", "vector3_list", "$w")
    assert vectors[0] == pytest.approx((0, 0, 0.1))
    assert vectors[1] == pytest.approx((0.01, 0, 0))


def test_letters_take_no_unit_and_come_out_upper_case():
    assert to_si(pv("q", ""), "count", "letter", "$l") == "Q"
    with pytest.raises(ValidationFailedError, match=r"\$l: a letter takes no unit, got 'cm'"):
        to_si(pv("q", "cm"), "count", "letter", "$l")
    with pytest.raises(ValidationFailedError, match="one letter A-Z, got 'ab'"):
        to_si(pv("ab", "1"), "count", "letter", "$l")


def test_a_unit_of_another_quantity_is_named_with_the_valid_units():
    with pytest.raises(ValidationFailedError) as error:
        to_si(pv(10, "N"), "length", "scalar", "$hover")
    message = str(error.value)
    assert "$hover" in message and "'N'" in message and "length" in message
    assert "valid: m, cm, mm" in message


def test_an_unknown_unit_is_rejected():
    with pytest.raises(ValidationFailedError, match="unit 'inch' is not a unit of length"):
        to_si(pv(1, "inch"), "length", "scalar", "$x")


@pytest.mark.parametrize(
    ("value", "shape", "match"),
    [
        ([1, 2], "vector3", "expected a 3-vector"),
        ("ten", "scalar", "expected a number in cm"),
        (float("nan"), "scalar", "not a finite length"),
        ([], "scalar_list", "non-empty list"),
        ([[1, 2, 3], [4, 5]], "vector3_list", "expected a 3-vector"),
    ],
)
def test_wrong_shapes_and_values_are_rejected(value, shape, match):
    with pytest.raises(ValidationFailedError, match=match):
        to_si(pv(value, "cm"), "length", shape, "$x")


def test_each_quantity_has_one_si_unit_of_factor_one():
    assert dict(SI_UNITS) == {
        "length": "m",
        "force": "N",
        "angle": "rad",
        "time": "s",
        "speed": "m/s",
        "fraction": "1",
        "count": "1",
    }
    assert all(UNIT_FACTORS[q][unit] == 1.0 for q, unit in SI_UNITS.items())


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("25 cm", ("25", "cm")),
        (" [[0, 0, 0.1], [0, 0.05, 0.1]] m ", ("[[0, 0, 0.1], [0, 0.05, 0.1]]", "m")),
        ("90 deg", ("90", "deg")),
        ("0.2", None),
        ('"close firmly"', None),
    ],
)
def test_a_value_with_its_unit_splits_into_both(text, expected):
    assert split_unit(text) == expected
