"""Human-readable rendering of a program: a script-like listing with its numbers.

    program: 2 steps; workspace x [0.150, 0.900] y [-0.600, 0.600] z [-0.020, 0.800] m; ...
    step 1 approach_ball  (duration 2.0 s, timeout 9.0 s, max 0.25 m/s)
      [1] PosAlign(eef_tcp → ball_body_center @ (0.512, -0.103, 0.031), along world_z,
          offset 0.100 m)   (one line in the output)
      [2] AxisAlign(eef_z → -world_z, full alignment)
    features:
      ball_body_center = (0.512, -0.103, 0.031) m  [ball]

Positions in metres (3 decimals), angles in degrees (1 decimal), forces in newtons.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from types import MappingProxyType
from typing import Any

from common.contracts.controllers import (
    AxisAlign,
    AxisWaypoint,
    ControllerBase,
    ForceConstant,
    GripperControl,
    PosAlign,
    PosDMPLetter,
    PosDMPSpiral,
    PosWaypoint,
)
from common.contracts.features import EefAxis, EefTcp, FeatureBase, WorldAxis, is_keypoint
from common.contracts.program import Program, ProgramStep


def _triple(values: object) -> str:
    return "(" + ", ".join(f"{float(v):.3f}" for v in values) + ")"  # type: ignore[attr-defined]


def _deg(radians: float) -> str:
    return f"{math.degrees(radians):.1f}°"


FeatureText = Callable[[FeatureBase], str]


def _pos_align(c: PosAlign, f: FeatureText) -> str:
    if c.axis is None:
        return f"PosAlign({c.control} → {f(c.reference)}, offset {_triple(c.offset)} m)"
    return (
        f"PosAlign({c.control} → {f(c.reference)}, along {f(c.axis)}, "
        f"offset {float(c.offset):.3f} m)"  # type: ignore[arg-type]
    )


def _pos_waypoint(c: PosWaypoint, f: FeatureText) -> str:
    offsets = ", ".join(
        f"{o:.3f}" if isinstance(o, float) else _triple(o)
        for o in c.offsets  # type: ignore[union-attr]
    )
    return f"PosWaypoint({c.control} → {f(c.reference)}, along {f(c.axis)}, offsets [{offsets}] m)"


def _axis_align(c: AxisAlign, f: FeatureText) -> str:
    if c.about is None:
        return f"AxisAlign({c.control} → {f(c.reference)}, full alignment)"
    return (
        f"AxisAlign({c.control} → {f(c.reference)}, about {f(c.about)}, "
        f"angle {_deg(float(c.angle))})"  # type: ignore[arg-type]
    )


def _axis_waypoint(c: AxisWaypoint, f: FeatureText) -> str:
    angles = ", ".join(_deg(a) for a in c.angles)  # type: ignore[union-attr]
    return f"AxisWaypoint({c.control} → {f(c.reference)}, about {f(c.about)}, angles [{angles}])"


def _force(c: ForceConstant, f: FeatureText) -> str:
    return f"ForceConstant(along {f(c.axis)}, {float(c.force):.1f} N)"  # type: ignore[arg-type]


def _gripper(c: GripperControl, f: FeatureText) -> str:
    del f
    time = float(c.time)  # type: ignore[arg-type]
    when = "once the others converge" if time >= 1.0 else f"at t = {time:.2f}"
    return f"GripperControl({c.state} {when})"


def _spiral(c: PosDMPSpiral, f: FeatureText) -> str:
    return (
        f"PosDMPSpiral({c.control} around {f(c.center)}, plane ⟂ {f(c.axis)}, "
        f"radius {float(c.radius):.3f} m)"  # type: ignore[arg-type]
    )


def _letter(c: PosDMPLetter, f: FeatureText) -> str:
    return (
        f"PosDMPLetter({c.control} writes {c.letter.upper()!r} "
        f"{float(c.height):.3f} m tall from {f(c.origin)}, "  # type: ignore[arg-type]
        f"plane ⟂ {f(c.axis)})"
    )


_LINES: MappingProxyType[type, Callable[[Any, FeatureText], str]] = MappingProxyType(
    {
        PosAlign: _pos_align,
        PosWaypoint: _pos_waypoint,
        AxisAlign: _axis_align,
        AxisWaypoint: _axis_waypoint,
        ForceConstant: _force,
        GripperControl: _gripper,
        PosDMPSpiral: _spiral,
        PosDMPLetter: _letter,
    }
)


class _Renderer:
    def __init__(self, program: Program) -> None:
        self.program = program

    def feature(self, feature: FeatureBase) -> str:
        entry = self.program.features.get(str(feature))
        if entry is None or entry.value is None:
            return str(feature)
        return f"{feature} @ {_triple(entry.value)}"

    def controller(self, c: ControllerBase) -> str:
        line = _LINES.get(type(c))
        return c.render() if line is None else line(c, self.feature)

    def step(self, number: int, step: ProgramStep) -> list[str]:
        lines = [
            f"step {number} {step.name}  (duration {step.duration_s:.1f} s, "
            f"timeout {step.timeout_s:.1f} s, max {step.max_speed_mps:.2f} m/s)"
        ]
        lines += [f"  [{i}] {self.controller(c)}" for i, c in enumerate(step.controllers, 1)]
        return lines

    def header(self) -> str:
        e = self.program.envelope
        box = " ".join(
            f"{axis} [{lo:.3f}, {hi:.3f}]"
            for axis, lo, hi in zip("xyz", e.workspace_min_m, e.workspace_max_m, strict=True)
        )
        return (
            f"program: {len(self.program.steps)} steps; workspace {box} m; "
            f"max force {e.max_force_n:.1f} N; max speed {e.max_speed_mps:.2f} m/s; "
            f"max angular speed {e.max_angular_speed_radps:.2f} rad/s"
        )

    def features(self) -> list[str]:
        lines = ["features:"]
        for text, entry in self.program.features.items():
            definition = entry.definition
            if isinstance(definition, EefTcp | EefAxis):
                value = "from the robot state"
            elif isinstance(definition, WorldAxis):
                value = "fixed base axis"
            elif entry.value is None:
                value = "derived every tick"
            else:
                unit = " m" if is_keypoint(definition) else ""
                value = _triple(entry.value) + unit
            owner = f"  [{entry.object}]" if entry.object else ""
            lines.append(f"  {text} = {value}{owner}")
        return lines


def render_program(program: Program) -> str:
    """The script-like listing of ``program`` (deterministic; ends with a newline)."""
    renderer = _Renderer(program)
    lines = [renderer.header()]
    for number, step in enumerate(program.steps, 1):
        lines += renderer.step(number, step)
    lines += renderer.features()
    return "\n".join(lines) + "\n"
