"""Hand-written lifted skills reach their success predicates on the simulated robot.

Each fixture (``fixtures/<task>.json``) holds a scene, a seed, a lifted skill with parameter
placeholders and the parameter values (with units). The test grounds it from the simulator's
ground truth (the Vision Module never does), compiles it, runs it and evaluates the task.
"""

from __future__ import annotations

import pytest

from common.contracts.robot import EvaluateRequest, ResetRequest
from common.runtime.settings import ExecutorSettings
from services.executor.runner import ProgramRunner
from services.sim_robot.sim import SimRobot
from tests.services.executor.sim_support import compile_fixture, load_fixture

pytestmark = pytest.mark.slow


@pytest.mark.parametrize(
    ("task", "seeds"),
    [
        ("ball_basket", (0, 3)),
        ("close_drawer", (0,)),
        ("erase_scribble", (0,)),
        ("unscrew_nut", (0,)),
        ("pour", (0,)),
    ],
    ids=lambda value: value if isinstance(value, str) else "-".join(map(str, value)),
)
def test_a_hand_written_skill_succeeds_in_simulation(task, seeds):
    fixture = load_fixture(task)
    assert fixture["scene"] == task
    for seed in seeds:
        with SimRobot() as robot:
            state = robot.reset(ResetRequest(scene=task, seed=seed)).robot_state
            program = compile_fixture(fixture, robot.scene, state)
            execution = ProgramRunner(robot, ExecutorSettings()).run(program, state)
            evaluation = robot.evaluate(EvaluateRequest(run_id="fixture", execution_version=1))
        assert execution.status == "completed", f"seed {seed}: {execution.reason}"
        assert all(s.status == "converged" for s in execution.steps)
        assert evaluation.success, f"seed {seed}: {evaluation.predicate}: {evaluation.metrics}"
