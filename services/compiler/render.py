"""Human-readable rendering of a program: a script-like listing with its numbers.

    program: 2 steps; workspace x [0.150, 0.900] y [-0.600, 0.600] z [-0.020, 0.800] m; ...
    step 1 approach_ball  (duration 2.0 s, timeout 9.0 s, max 0.25 m/s)
      [1] PosAlign(eef_tcp → ball_body_center @ (0.512, -0.103, 0.031), along world_z,
          offset 0.100 m)   (one line in the output)
      [2] AxisAlign(eef_z → -world_z, full alignment)
    features:
      ball_body_center = (0.512, -0.103, 0.031) m  [ball]

Positions in metres (3 decimals), angles in degrees (1 decimal), forces in newtons
(:mod:`common.lib.control.notation`). Each controller kind writes its own line and each
feature kind its own value (:mod:`common.lib.control.controllers`,
:mod:`common.lib.control.features`); this module lays out the listing.
"""

from __future__ import annotations

from common.contracts.controllers import ControllerBase
from common.contracts.features import FeatureBase
from common.contracts.program import Program, ProgramStep
from common.lib.control.notation import triple


class _Renderer:
    def __init__(self, program: Program) -> None:
        self.program = program

    def feature(self, feature: FeatureBase) -> str:
        entry = self.program.features.get(str(feature))
        if entry is None or entry.value is None:
            return str(feature)
        return f"{feature} @ {triple(entry.value)}"

    def controller(self, c: ControllerBase) -> str:
        return c.listing(self.feature)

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
            f"max angular speed {e.max_angular_speed_radps:.2f} rad/s; "
            f"max turn per step {e.max_step_turn_rad:.2f} rad"
        )

    def features(self) -> list[str]:
        lines = ["features:"]
        for text, entry in self.program.features.items():
            value = entry.definition.listing(entry.value)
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
