"""Test support: compiling the executor's fixtures with ground-truth groundings, running them.

Only tests read ground truth; the pipeline's Vision Module never does.
"""

from __future__ import annotations

import json
from pathlib import Path

from common.contracts.program import Program
from common.contracts.robot import RobotState
from common.contracts.skill import LiftedSkill, ParameterAssignment
from services.compiler.compile import compile_program
from tests.support.sim_truth import truth_grounding

FIXTURES = Path(__file__).resolve().parent / "fixtures"


def load_fixture(name: str) -> dict:
    """``fixtures/<name>.json``: scene, seed, lifted_skill, parameters."""
    return json.loads((FIXTURES / f"{name}.json").read_text())


def compile_fixture(fixture: dict, scene, state: RobotState) -> Program:
    """Compile a fixture's skill with a grounding taken from the simulator."""
    return compile_program(
        LiftedSkill.model_validate(fixture["lifted_skill"]),
        ParameterAssignment.model_validate(fixture["parameters"]),
        truth_grounding(scene, state),
    )
