"""Heuristic agents → geometric Vision Module → compiler → executor on the simulated robot.

For each task and seeds 0–2: the three heuristic roles write the skill from the scene's
first instruction and the rendered observation, the real geometric Vision Module
(``services/grounding``) grounds it, the compiler compiles it, ``ProgramRunner`` runs it on
an in-process ``SimRobot`` and the scene's predicate judges it.
The success table over seeds 0–9 comes from ``tests/benchmarks/bench_heuristic_tasks.py``.
"""

from __future__ import annotations

import pytest

from services.sim_robot.scenes import SCENES
from services.sim_robot.sim import SimRobot
from tests.services.agents.episode import run_one

pytestmark = pytest.mark.slow

SEEDS = (0, 1, 2)


@pytest.fixture(scope="module")
def robot():
    with SimRobot() as sim:
        yield sim


@pytest.mark.parametrize("task", list(SCENES))
def test_task_succeeds_on_seeds_0_to_2(task, robot):
    results = {seed: run_one(robot, task, seed, 0, truth=False) for seed in SEEDS}
    failed = {
        seed: (r["status"], r["reason"], r["metrics"])
        for seed, r in results.items()
        if not r["success"]
    }
    assert not failed, failed
