"""Parameter units → SI, per :data:`common.contracts.skill.Quantity`.

============  ===========================================  =========
quantity      accepted units                                SI unit
============  ===========================================  =========
length        m, cm, mm                                     m
force         N                                             N
angle         rad, deg                                      rad
time          s, ms                                         s
speed         m/s, cm/s, mm/s                               m/s
fraction      1, %                                          1
count         1                                             1
============  ===========================================  =========

Unit spellings are matched exactly after trimming white space (``"cm"``, not ``"CM"``), except
that ``"n"`` is accepted for newtons; the SI unit of each quantity is :data:`SI_UNITS`. A
value written with its unit is ``"<value> <unit>"`` (``"25 cm"``, ``"[[0, 0, 0.1]] m"``;
:func:`split_unit`). Letters (shape ``letter``) carry no unit: ``"1"``, ``""`` or
``"letter"``. Every error names the value, the unit and the quantity, and lists the units
that would have been accepted.
"""

from __future__ import annotations

import math
import re
from types import MappingProxyType
from typing import Any

from common.contracts.errors import ValidationFailedError
from common.contracts.skill import ParameterValue, Quantity, Shape

UNIT_FACTORS: MappingProxyType[str, MappingProxyType[str, float]] = MappingProxyType(
    {
        "length": MappingProxyType({"m": 1.0, "cm": 0.01, "mm": 0.001}),
        "force": MappingProxyType({"N": 1.0, "n": 1.0}),
        "angle": MappingProxyType({"rad": 1.0, "deg": math.pi / 180.0}),
        "time": MappingProxyType({"s": 1.0, "ms": 0.001}),
        "speed": MappingProxyType({"m/s": 1.0, "cm/s": 0.01, "mm/s": 0.001}),
        "fraction": MappingProxyType({"1": 1.0, "%": 0.01}),
        "count": MappingProxyType({"1": 1.0}),
    }
)
"""quantity → unit → factor to SI."""

SI_UNITS: MappingProxyType[str, str] = MappingProxyType(
    {
        quantity: next(unit for unit, factor in units.items() if factor == 1.0)
        for quantity, units in UNIT_FACTORS.items()
    }
)
"""quantity → its SI unit (m, N, rad, s, m/s, 1, 1)."""

LETTER_UNITS = ("1", "", "letter")

_VALUE_WITH_UNIT = re.compile(r"^\s*(?P<value>.+?)\s+(?P<unit>[A-Za-z/°%]+[A-Za-z/0-9]*)\s*$")


def split_unit(text: str) -> tuple[str, str] | None:
    """``"25 cm"`` → ``("25", "cm")``: the value text and the unit written after it, or None
    when no unit follows the value (or the text is a quoted string)."""
    match = _VALUE_WITH_UNIT.match(text)
    if match is None or text.strip().startswith('"'):
        return None
    return match["value"], match["unit"]


SIValue = float | tuple[float, float, float] | list[float] | list[tuple[float, float, float]] | str
"""A converted parameter: scalar, 3-vector, list of scalars or 3-vectors, or a letter."""


def unit_factor(unit: str, quantity: Quantity, name: str = "value") -> float:
    """The factor that turns ``unit`` into the SI unit of ``quantity``."""
    units = UNIT_FACTORS.get(quantity)
    if units is None:
        raise ValidationFailedError(
            f"{name}: unknown quantity {quantity!r}; valid: {', '.join(UNIT_FACTORS)}"
        )
    key = unit.strip()
    if key not in units:
        raise ValidationFailedError(
            f"{name}: unit {unit!r} is not a unit of {quantity}; valid: "
            + ", ".join(u for u in units if u != "n")
        )
    return units[key]


def _number(value: Any, name: str, unit: str, quantity: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValidationFailedError(
            f"{name}: expected a number in {unit} ({quantity}), got {value!r}"
        )
    if not math.isfinite(value):
        raise ValidationFailedError(f"{name}: {value!r} {unit} is not a finite {quantity}")
    return float(value)


def _vector(value: Any, name: str, unit: str, quantity: str) -> list[float]:
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise ValidationFailedError(
            f"{name}: expected a 3-vector [x, y, z] in {unit} ({quantity}), got {value!r}"
        )
    return [_number(v, name, unit, quantity) for v in value]


def to_si(parameter: ParameterValue, quantity: Quantity, shape: Shape, name: str) -> SIValue:
    """Convert one parameter value to SI.

    ``name`` (the placeholder, e.g. ``"$hover_height"``) prefixes every error message.
    Shapes: ``scalar`` → float; ``vector3`` → 3-tuple; ``scalar_list`` → list of floats;
    ``vector3_list`` → list whose items are 3-tuples (scalars are allowed among them and stay
    scalars: a waypoint along the axis); ``letter`` → one upper-case letter.
    """
    value, unit = parameter.value, parameter.unit
    if shape == "letter":
        if unit.strip() not in LETTER_UNITS:
            raise ValidationFailedError(
                f"{name}: a letter takes no unit, got {unit!r}; use one of "
                + ", ".join(repr(u) for u in LETTER_UNITS)
            )
        if not isinstance(value, str) or len(value) != 1 or not value.isascii():
            raise ValidationFailedError(f"{name}: expected one letter A-Z, got {value!r}")
        if not value.isalpha():
            raise ValidationFailedError(f"{name}: expected one letter A-Z, got {value!r}")
        return value.upper()
    factor = unit_factor(unit, quantity, name)
    if shape == "scalar":
        return _number(value, name, unit, quantity) * factor
    if shape == "vector3":
        x, y, z = (v * factor for v in _vector(value, name, unit, quantity))
        return (x, y, z)
    if not isinstance(value, list) or not value:
        raise ValidationFailedError(
            f"{name}: expected a non-empty list ({shape}) in {unit} ({quantity}), got {value!r}"
        )
    if shape == "scalar_list":
        return [_number(v, name, unit, quantity) * factor for v in value]
    if shape == "vector3_list":
        out: list[Any] = []
        for item in value:
            if isinstance(item, list | tuple):
                x, y, z = (v * factor for v in _vector(item, name, unit, quantity))
                out.append((x, y, z))
            else:
                out.append(_number(item, name, unit, quantity) * factor)
        return out
    raise ValidationFailedError(
        f"{name}: unknown shape {shape!r}; valid: scalar, vector3, scalar_list, vector3_list, "
        "letter"
    )
