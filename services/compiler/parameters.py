"""Placeholders → SI numbers: completeness, units, and the quantity each field expects.

Every used placeholder must have a value and every value must belong to a declared
placeholder. A value is converted to SI by its declaration (:mod:`common.contracts.units`), and the
declaration must match what the controller field expects: each controller kind declares the
quantity and shapes of its numeric fields (``ControllerBase.quantities``, e.g. PosAlign.offset:
length, scalar with an axis or vector3; PosDMPLetter.letter: any quantity, letter), and a
step's ``duration`` is a scalar time, its ``speed`` a scalar speed.

Numbers are rounded to :data:`DECIMALS` places (µm, µrad, µN) so that output never depends
on float noise.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Any

from pydantic import ValidationError

from common.contracts.controllers import ControllerBase, is_placeholder, placeholder_name
from common.contracts.errors import ValidationFailedError
from common.contracts.skill import LiftedSkill, ParameterAssignment
from common.contracts.units import SIValue, to_si
from common.lib.control.controllers.registry import KINDS

DECIMALS = 6

FIELD_QUANTITIES: MappingProxyType[str, tuple[str | None, frozenset[str]]] = MappingProxyType(
    {
        **{
            f"{kind.type_name()}.{name}": (expected.quantity, frozenset(expected.shapes))
            for kind in KINDS
            for name, expected in kind.quantities.items()
        },
        "step.duration": ("time", frozenset({"scalar"})),
        "step.speed": ("speed", frozenset({"scalar"})),
    }
)
"""``<Type>.<field>`` → (expected quantity or None for any, accepted shapes)."""


def rounded(value: Any) -> Any:
    """``value`` with every float rounded to :data:`DECIMALS` places (and -0.0 made 0.0).

    Ints become floats; tuples, lists and dict values are rounded recursively.
    """
    if isinstance(value, float | int) and not isinstance(value, bool):
        return round(float(value), DECIMALS) + 0.0
    if isinstance(value, tuple | list):
        return type(value)(rounded(v) for v in value)
    if isinstance(value, dict):
        return {k: rounded(v) for k, v in value.items()}
    return value


def convert_parameters(lifted: LiftedSkill, assignment: ParameterAssignment) -> dict[str, SIValue]:
    """Check completeness and convert every used placeholder's value to SI (name → value)."""
    used = lifted.placeholders()
    declared = [p.name for p in lifted.parameters]
    given = assignment.values
    missing = [name for name in used if name not in given]
    extra = sorted(name for name in given if name not in declared)
    problems = []
    if missing:
        problems.append("missing values for " + ", ".join(f"${n}" for n in missing))
    if extra:
        problems.append(
            "values for undeclared placeholders "
            + ", ".join(f"${n}" for n in extra)
            + "; declared: "
            + (", ".join(f"${n}" for n in declared) or "none")
        )
    if problems:
        raise ValidationFailedError("parameters: " + "; ".join(problems), cause="parameters")
    out: dict[str, SIValue] = {}
    for name in used:
        spec = lifted.spec(name)
        assert spec is not None  # LiftedSkill validates that used placeholders are declared
        try:
            out[name] = rounded(to_si(given[name], spec.quantity, spec.shape, f"${name}"))
        except ValidationFailedError as exc:
            exc.cause = "parameters"  # a unit or shape the Parameter Setter got wrong
            raise
    return out


def check_field(lifted: LiftedSkill, where: str, field: str, placeholder: str) -> None:
    """Reject a placeholder whose declared quantity/shape does not fit ``field``."""
    expected = FIELD_QUANTITIES.get(field)
    if expected is None:
        return
    quantity, shapes = expected
    spec = lifted.spec(placeholder)
    assert spec is not None
    if (quantity is not None and spec.quantity != quantity) or spec.shape not in shapes:
        wanted = f"a {quantity}" if quantity is not None else "a value"
        raise ValidationFailedError(
            f"{where}: {field} expects {wanted} ({' or '.join(sorted(shapes))}), but "
            f"${placeholder} is declared as {spec.quantity} ({spec.shape})",
            cause="lifted_skill",
        )


def ground_controller(
    lifted: LiftedSkill, controller: ControllerBase, values: dict[str, SIValue], where: str
) -> ControllerBase:
    """Substitute SI values for the placeholders of one controller and re-validate it."""
    data = controller.model_dump(mode="json")
    for field_name in type(controller).model_fields:
        value = getattr(controller, field_name)
        if is_placeholder(value):
            name = placeholder_name(value)
            check_field(lifted, where, f"{controller.type}.{field_name}", name)
            data[field_name] = values[name]
    try:
        return type(controller).model_validate(rounded(data))
    except ValidationError as exc:
        details = "; ".join(
            f"{'.'.join(str(p) for p in error['loc']) or 'value'}: {error['msg']}"
            for error in exc.errors()
        )
        raise ValidationFailedError(
            f"{where}: {controller.type} is invalid: {details}", cause="parameters"
        ) from None


def step_value(
    lifted: LiftedSkill, value: Any, values: dict[str, SIValue], field: str, where: str
) -> float | None:
    """A step's duration or speed in SI (None when omitted)."""
    if value is None:
        return None
    if is_placeholder(value):
        name = placeholder_name(value)
        check_field(lifted, where, field, name)
        value = values[name]
    return float(rounded(float(value)))
