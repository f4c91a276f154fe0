"""The hybrid force + spiral program on the table, shared by the tests and the benchmark."""

from __future__ import annotations

from common.contracts.grounding import Evidence, GroundedKeypoint, Grounding
from common.contracts.program import Program
from common.contracts.skill import LiftedSkill, ParameterAssignment
from services.compiler.compile import compile_program

TABLE_SPOT = (0.42, 0.0, 0.0)
"""A free spot of the ``ball_basket`` table (base frame, m): the spiral's centre."""

RADIUS_M = 0.04
FORCE_N = 5.0
SPIRAL_STEP = 2
"""Index of the spiral step in :func:`hybrid_program`."""


def _step(subtask: str, *controllers: dict, **timing: float) -> dict:
    return {"subtask": subtask, "controllers": list(controllers), **timing}


def hybrid_program(duration_s: float = 16.0) -> Program:
    """Approach the table, press with 5 N, then trace a 4 cm spiral while pressing."""
    down = {"type": "AxisAlign", "control": "eef_z", "reference": "-world_z"}
    press = {"type": "ForceConstant", "axis": "-world_z", "force": FORCE_N}
    hold = [
        {
            "type": "PosAlign",
            "control": "eef_tcp",
            "reference": "table_surface_center",
            "axis": axis,
        }
        for axis in ("world_x", "world_y")
    ]
    lifted = LiftedSkill.model_validate(
        {
            "steps": [
                _step(
                    "approach_table",
                    {
                        "type": "PosAlign",
                        "control": "eef_tcp",
                        "reference": "table_surface_center",
                        "offset": (0.0, 0.0, 0.03),
                    },
                    down,
                    {"type": "GripperControl", "state": "close", "time": 0.0},
                ),
                _step("press_on_table", press, *hold, down),
                _step(
                    "trace_spiral",
                    press,
                    {
                        "type": "PosDMPSpiral",
                        "center": "table_surface_center",
                        "axis": "world_z",
                        "radius": RADIUS_M,
                    },
                    down,
                    duration=duration_s,
                    speed=0.1,
                ),
            ]
        }
    )
    grounding = Grounding(
        keypoints={
            "table_surface_center": GroundedKeypoint(
                position=TABLE_SPOT, object="table", evidence=Evidence(method="geometric")
            )
        }
    )
    return compile_program(lifted, ParameterAssignment(values={}), grounding)
