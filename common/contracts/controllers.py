"""Task-axis controllers (Table II of the paper), lifted or grounded.

One class per controller type, discriminated by ``type``. A *lifted* controller may hold
parameter placeholders (``"$hover_height"``) wherever a number goes; a *grounded* controller
(inside a :class:`~common.contracts.program.Program`) holds only numbers. Feature fields are
feature definitions in their textual form (see :mod:`common.contracts.features`).

Numbers are SI in the robot base frame: metres, newtons, radians; ``time`` is normalised
subtask time in [0, 1].
"""

from __future__ import annotations

import re
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, Field, model_validator

from common.contracts.base import Model, Vec3
from common.contracts.features import AxisText, EefTcp, FeatureBase, KeypointText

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


def _render(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_render(v) for v in value) + "]"
    return str(value)


class ControllerBase(Model):
    """Behaviour shared by every controller type."""

    type: str

    def features(self) -> tuple[FeatureBase, ...]:
        """Every feature definition this controller reads, in field order."""
        return tuple(
            value
            for name in type(self).model_fields
            if isinstance(value := getattr(self, name), FeatureBase)
        )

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


class PosAlign(ControllerBase):
    """Drive ``axis·(control − reference)`` to ``offset`` (m): one translational row.

    Without ``axis``, all three translational rows: ``control − reference`` is driven to the
    ``offset`` 3-vector (base frame; a scalar here must be 0).
    """

    type: Literal["PosAlign"] = "PosAlign"
    control: KeypointText
    reference: KeypointText
    axis: AxisText | None = None
    offset: OffsetParam = 0.0

    @model_validator(mode="after")
    def _offset_matches_axis(self) -> PosAlign:
        if self.axis is not None and isinstance(self.offset, tuple):
            raise ValueError("offset: with an axis the offset is a scalar along it (m)")
        if self.axis is None and isinstance(self.offset, float) and self.offset != 0.0:
            raise ValueError(
                "offset: without an axis the offset is a 3-vector in the base frame (m); "
                "give an axis for a scalar offset"
            )
        return self


class PosWaypoint(ControllerBase):
    """Like PosAlign through a sequence of offsets (m).

    Each offset is a scalar along ``axis`` or a 3-vector in the task frame whose z is
    ``axis`` (see :func:`common.lib.geometry.task_frame`).
    """

    type: Literal["PosWaypoint"] = "PosWaypoint"
    control: KeypointText
    reference: KeypointText
    axis: AxisText
    offsets: OffsetListParam

    @model_validator(mode="after")
    def _non_empty(self) -> PosWaypoint:
        if isinstance(self.offsets, list) and not self.offsets:
            raise ValueError("offsets: give at least one waypoint offset")
        return self


class AxisAlign(ControllerBase):
    """Rotate about ``about`` until ``control`` meets ``reference`` turned by ``angle`` (rad).

    Without ``about``, full alignment of ``control`` with ``reference`` (two rotational rows).
    """

    type: Literal["AxisAlign"] = "AxisAlign"
    control: AxisText
    reference: AxisText
    about: AxisText | None = None
    angle: ScalarParam = 0.0


class AxisWaypoint(ControllerBase):
    """Like AxisAlign through a sequence of angles (rad) about ``about`` (e.g. unscrewing)."""

    type: Literal["AxisWaypoint"] = "AxisWaypoint"
    control: AxisText
    reference: AxisText
    about: AxisText
    angles: AngleListParam

    @model_validator(mode="after")
    def _non_empty(self) -> AxisWaypoint:
        if isinstance(self.angles, list) and not self.angles:
            raise ValueError("angles: give at least one waypoint angle")
        return self


class ForceConstant(ControllerBase):
    """Hold a force of ``force`` newtons along ``axis``; that direction leaves motion control."""

    type: Literal["ForceConstant"] = "ForceConstant"
    axis: AxisText
    force: ScalarParam


class GripperControl(ControllerBase):
    """Set the gripper to ``state`` at normalised subtask time ``time`` ∈ [0, 1]."""

    type: Literal["GripperControl"] = "GripperControl"
    state: Literal["open", "close"]
    time: ScalarParam = 0.0

    @model_validator(mode="after")
    def _time_in_range(self) -> GripperControl:
        if isinstance(self.time, float) and not 0.0 <= self.time <= 1.0:
            raise ValueError(f"time: normalised subtask time must be in [0, 1], got {self.time}")
        return self


class PosDMPSpiral(ControllerBase):
    """A learned spiral of radius ``radius`` (m) around ``center`` in the plane ⟂ ``axis``.

    ``control`` is the point that traces it (the TCP unless a held tool's tip is named).
    """

    type: Literal["PosDMPSpiral"] = "PosDMPSpiral"
    center: KeypointText
    axis: AxisText
    radius: ScalarParam
    control: KeypointText = EefTcp()


class PosDMPLetter(ControllerBase):
    """A learned stroke of ``letter`` (``height`` m tall) at ``origin`` in the plane ⟂ ``axis``."""

    type: Literal["PosDMPLetter"] = "PosDMPLetter"
    origin: KeypointText
    axis: AxisText
    letter: LetterParam
    height: ScalarParam = 0.05
    control: KeypointText = EefTcp()


Controller = Annotated[
    PosAlign
    | PosWaypoint
    | AxisAlign
    | AxisWaypoint
    | ForceConstant
    | GripperControl
    | PosDMPSpiral
    | PosDMPLetter,
    Field(discriminator="type"),
]
"""Any controller of Table II, discriminated by its ``type`` field."""

CONTROLLER_TYPES: tuple[str, ...] = (
    "PosAlign",
    "PosWaypoint",
    "AxisAlign",
    "AxisWaypoint",
    "ForceConstant",
    "GripperControl",
    "PosDMPSpiral",
    "PosDMPLetter",
)
