"""What every controller schema shares: the base class, parameter placeholders, field types.

A *lifted* controller may hold parameter placeholders (``"$hover_height"``) wherever a number
goes; a *grounded* controller (inside a :class:`~common.contracts.program.Program`) holds only
numbers. Feature fields are feature definitions in their textual form
(:mod:`common.lib.control.features`).

Numbers are SI in the robot base frame: metres, newtons, radians; ``time`` is normalised
subtask time in [0, 1].

A controller type is its schema class: besides its fields it declares, as class attributes,
everything else about the type (:class:`ControllerBase`), so each module of this package is
one schema class and its run-time class.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Annotated, Any, ClassVar

from pydantic import AfterValidator, Field
from pydantic_core import PydanticUndefined

from common.contracts.base import Model, Vec3
from common.lib.control.controllers.kind import ControllerFactory, PlanContext, PlanHint
from common.lib.control.features import GRAMMAR, FeatureBase
from common.lib.control.features.base import feature_values

if TYPE_CHECKING:
    from common.contracts.skill import Quantity, Shape

PLACEHOLDER_PATTERN = r"^\$[a-z][a-z0-9_]*$"
_PLACEHOLDER = re.compile(PLACEHOLDER_PATTERN)


def _check_placeholder(value: str) -> str:
    if not _PLACEHOLDER.match(value):
        raise ValueError(
            f"{value!r} is neither a number nor a placeholder; placeholders look like "
            "'$hover_height' (a '$', then lower-case letters, digits and '_')"
        )
    return value


Placeholder = Annotated[
    str,
    AfterValidator(_check_placeholder),
    Field(description="a parameter placeholder: '$' + name, e.g. '$hover_height'"),
]
"""A named parameter, filled by the Parameter Setter."""

ScalarParam = float | Placeholder
VectorParam = Vec3 | Placeholder
OffsetParam = float | Vec3 | Placeholder
OffsetListParam = list[float | Vec3] | Placeholder
AngleListParam = list[float] | Placeholder
LetterParam = Annotated[str, Field(pattern=r"^([A-Za-z]|\$[a-z][a-z0-9_]*)$")]


def is_placeholder(value: Any) -> bool:
    """True if ``value`` is a placeholder string such as ``"$radius"``."""
    return isinstance(value, str) and bool(_PLACEHOLDER.match(value))


def placeholder_name(value: str) -> str:
    """``"$radius"`` → ``"radius"``."""
    return value[1:]


def require_items(value: Any, message: str) -> None:
    """A list given (not a placeholder) must hold at least one item; else ValueError."""
    if isinstance(value, list) and not value:
        raise ValueError(message)


def keypoint_field(meaning: str, default: Any = PydanticUndefined) -> Any:
    """A keypoint field described by ``meaning`` and the feature grammar (JSON Schema)."""
    return Field(default, description=f"{meaning}; a keypoint feature: {GRAMMAR}")


def axis_field(meaning: str, default: Any = PydanticUndefined) -> Any:
    """An axis field described by ``meaning`` and the feature grammar (JSON Schema)."""
    return Field(default, description=f"{meaning}; an axis feature: {GRAMMAR}")


FeatureShow = Callable[[FeatureBase], str]
"""Shows a feature in the program listing, with its grounded value if it has one."""


def relation(spec: Any, show: FeatureShow) -> str:
    """``eef_tcp → ball_body_center @ (…)``: a controlled feature and its reference."""
    return f"{spec.control} → {show(spec.reference)}"


@dataclass(frozen=True)
class FieldQuantity:
    """What a placeholder in a numeric field must be declared as.

    ``quantity`` None accepts any quantity (e.g. a letter); ``shapes`` the accepted shapes.
    """

    quantity: Quantity | None
    shapes: frozenset[Shape]


def field_quantities(**fields: FieldQuantity) -> Mapping[str, FieldQuantity]:
    """A controller type's ``quantities``: field name → what its placeholder is declared as."""
    return MappingProxyType(fields)


def _render(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_render(v) for v in value) + "]"
    return str(value)


class ControllerBase(Model):
    """Behaviour shared by every controller type, and what each type declares of itself.

    A controller type (one of Table II) declares, besides its fields:

    * ``runtime`` — its run-time controller, ``runtime(spec, label, features, duration_s)``,
      whose ``objective(ctx)`` is called every tick
      (:class:`~common.lib.control.controllers.kind.TaskController`);
    * ``prompt`` — the objective column of its row in the prompt's controller table; the first
      column (:meth:`signature`) comes from its fields;
    * ``order`` — its row in Table II (the prompt table, ``CONTROLLER_TYPES`` and the union);
    * ``quantities`` — the physical quantity and shapes a placeholder in each numeric field
      must be declared with (:class:`FieldQuantity`);
    * :meth:`listing` — its line in the program listing;
    * :meth:`plan` — its compile-time facts for the compiler's walk, when it has any;
    * :meth:`check` — a sanity rule on grounded values, when it has one.
    """

    type: str

    runtime: ClassVar[ControllerFactory]
    prompt: ClassVar[str]
    order: ClassVar[int]
    quantities: ClassVar[Mapping[str, FieldQuantity]] = MappingProxyType({})

    @classmethod
    def type_name(cls) -> str:
        """The ``type`` literal, e.g. ``"PosAlign"``."""
        return str(cls.model_fields["type"].default)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The fields other than ``type``, in order."""
        return tuple(name for name in cls.model_fields if name != "type")

    @classmethod
    def signature(cls) -> str:
        """``PosAlign(control, reference, axis, offset)``: the prompt table's first column."""
        return f"{cls.type_name()}({', '.join(cls.field_names())})"

    def listing(self, show: FeatureShow) -> str:
        """Its line in the program listing, given a function that shows a feature with its
        grounded value (``"ball_body_center @ (0.512, -0.103, 0.031)"``)."""
        raise NotImplementedError

    def plan(self, controller: Any, ctx: PlanContext) -> PlanHint:
        """Compile-time facts for the compiler's walk (targets to keep in the workspace, where
        it drives its point, path length, turn, DMP peak speed, push force, gripper action),
        from the built ``controller`` and ``ctx``; by default none."""
        del controller, ctx
        return PlanHint()

    def check(self) -> str | None:
        """A sanity rule on grounded values: a message, or None when fine (the default)."""
        return None

    def features(self) -> tuple[FeatureBase, ...]:
        """Every feature definition this controller reads, in field order."""
        return feature_values(self)

    def placeholders(self) -> tuple[str, ...]:
        """Names (without ``$``) of every placeholder in this controller, in field order."""
        return tuple(
            placeholder_name(value)
            for name in type(self).model_fields
            if is_placeholder(value := getattr(self, name))
        )

    def is_grounded(self) -> bool:
        """True when no field is a placeholder."""
        return not self.placeholders()

    def render(self) -> str:
        """One line in the paper's notation, e.g. ``ForceConstant(-world_z, force=5)``."""
        args = []
        for name in type(self).model_fields:
            if name == "type":
                continue
            value = getattr(self, name)
            if value is None:
                continue
            required = type(self).model_fields[name].is_required()
            positional = isinstance(value, FeatureBase) and required
            args.append(_render(value) if positional else f"{name}={_render(value)}")
        return f"{self.type}({', '.join(args)})"
