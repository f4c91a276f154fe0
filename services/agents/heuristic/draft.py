"""Building a lifted skill step by step: controllers, placeholders and their declarations.

:class:`SkillDraft` collects steps and declares each placeholder once (name, quantity, shape,
description) the first time a step uses it; the helpers below write the controllers of
Table II in the textual feature forms of :mod:`common.contracts.features`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from common.contracts import controllers as ctl
from common.contracts.errors import AgentError
from common.contracts.skill import LiftedSkill, LiftedStep, ParameterSpec, Quantity, Shape
from common.lib.perception.words import slug


def keypoint(label: str, part: str) -> str:
    """``keypoint("soda can", "body_center")`` → ``"soda_can_body_center"``."""
    return f"{slug(label)}_{part}"


@dataclass
class SkillDraft:
    """Steps and placeholder declarations of a lifted skill being written."""

    steps: list[LiftedStep] = field(default_factory=list)
    parameters: dict[str, ParameterSpec] = field(default_factory=dict)

    def param(
        self, name: str, quantity: Quantity, description: str, shape: Shape = "scalar"
    ) -> str:
        """Declare placeholder ``name`` (once) and return its ``$name`` text."""
        existing = self.parameters.get(name)
        if existing is not None and (existing.quantity, existing.shape) != (quantity, shape):
            raise AgentError(
                f"placeholder ${name} declared as {existing.quantity} {existing.shape} and "
                f"again as {quantity} {shape}"
            )
        if existing is None:
            self.parameters[name] = ParameterSpec(
                name=name, quantity=quantity, shape=shape, description=description
            )
        return f"${name}"

    def add(
        self,
        subtask: str,
        controllers: list,
        *,
        duration: str | float | None = None,
        speed: str | float | None = None,
    ) -> LiftedStep:
        """Append one step realising ``subtask``."""
        step = LiftedStep(subtask=subtask, controllers=controllers, duration=duration, speed=speed)
        self.steps.append(step)
        return step

    def skill(self) -> LiftedSkill:
        """The finished :class:`LiftedSkill` (only placeholders still used are declared)."""
        used = {name for step in self.steps for name in step.placeholders()}
        return LiftedSkill(
            steps=list(self.steps),
            parameters=[spec for name, spec in self.parameters.items() if name in used],
        )


# --- controller helpers (textual features) ----------------------------------------------------


def align(control: str, reference: str, axis: str | None = None, offset=0.0) -> ctl.PosAlign:
    """ctl.PosAlign: drive ``axis·(control − reference)`` to ``offset`` (all rows without axis)."""
    if axis is None and offset == 0.0:
        offset = (0.0, 0.0, 0.0)
    return ctl.PosAlign(control=control, reference=reference, axis=axis, offset=offset)


def point_down() -> ctl.AxisAlign:
    """The gripper's approach axis straight down."""
    return ctl.AxisAlign(control="eef_z", reference="-world_z")


def point_along(axis: str) -> ctl.AxisAlign:
    """The gripper's approach axis along ``axis``."""
    return ctl.AxisAlign(control="eef_z", reference=axis)


def pinch_yaw(angle: str | float) -> ctl.AxisAlign:
    """The pinch axis (eef y) turned ``angle`` about world z from world x."""
    return ctl.AxisAlign(control="eef_y", reference="world_x", about="world_z", angle=angle)


def pinch_along(axis: str) -> ctl.AxisAlign:
    """The pinch axis (eef y) along the horizontal part of ``axis`` (turning about world z)."""
    return ctl.AxisAlign(control="eef_y", reference=axis, about="world_z")


def gripper(state: str, time: float = 0.0, by: str | float | None = None) -> ctl.GripperControl:
    """Open or close the gripper at normalised step time ``time`` (an opening ``by`` this
    much wider than the fingers are, m; None: all the way)."""
    return ctl.GripperControl(state=state, time=time, by=by)


def push(axis: str, force: str | float) -> ctl.ForceConstant:
    """Push with ``force`` newtons along ``axis``."""
    return ctl.ForceConstant(axis=axis, force=force)


def turn(about: str, angles: str, control: str = "eef_x") -> ctl.AxisWaypoint:
    """Turn ``control`` about ``about`` through ``angles`` relative to where it starts."""
    return ctl.AxisWaypoint(control=control, reference=control, about=about, angles=angles)


def spiral(center: str, axis: str, radius: str | float, control: str) -> ctl.PosDMPSpiral:
    """A spiral of ``radius`` around ``center`` in the plane ⟂ ``axis``, traced by ``control``."""
    return ctl.PosDMPSpiral(center=center, axis=axis, radius=radius, control=control)
