"""Heuristic agents → geometric Vision Module → compiler → executor on the simulated robot.

For each task and seeds 0–2: the three heuristic roles write the skill from the scene's
first instruction and the rendered observation, the real geometric Vision Module
(``services/grounding``) grounds it, the compiler compiles it, ``ProgramRunner`` runs it on
an in-process ``SimRobot`` and the scene's predicate judges it.
The success table over seeds 0–9 comes from ``tests/benchmarks/bench_heuristic_tasks.py``.
"""

from __future__ import annotations

import mujoco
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


def _distractors_touched(robot: SimRobot) -> set[str]:
    """The distractor bodies in contact with the brush now."""
    model, data = robot.scene.model, robot.scene.data
    touched = set()
    for contact in data.contact[: data.ncon]:
        names = {
            mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[geom]) or ""
            for geom in (contact.geom1, contact.geom2)
        }
        if "brush" in names:
            touched |= {name for name in names if name.startswith("distractor")}
    return touched


def test_a_stroke_turned_around_a_piece_keeps_its_brush_off_what_stands_beside_it(
    robot, monkeypatch
):
    """Realistic seed 16000: a lemon stands behind a piece, so the brush comes down turned
    around it. Judged with the face's length as measured (a centimetre or two short of the
    real brush), the turned brush came to rest on the lemon, 5 cm above the table, and rode
    over the piece; with the margin past the face's ends it never touches the lemon. (Whether
    every piece ends in the dustpan also depends on pieces the first stroke pushes along and
    sideways, which the open loop does not see.)"""
    touched: set[str] = set()
    step = robot.step

    def watched(request):
        state = step(request)
        touched.update(_distractors_touched(robot))
        return state

    monkeypatch.setattr(robot, "step", watched)
    result = run_one(robot, "sweep", 16000, 0, truth=False, condition="realistic")
    assert result["status"] == "completed", result["reason"]
    turns = {k: v for k, v in result["parameters"].items() if k.startswith("stroke_turn_")}
    assert any(turn != 0.0 for turn in turns.values()), turns  # one turned around the lemon
    assert not touched, touched


def test_a_can_standing_in_front_of_the_button_is_moved_aside_before_the_press(robot):
    """Realistic seed 17009: a can stands in front of the microwave's start button, taller
    than it; no approach takes the hand over it (it was struck, 18 N, and the button never
    moved). The plan picks the can up, sets it down out of the hand's way along the
    microwave's face, then presses the button."""
    result = run_one(robot, "microwave", 17009, 0, truth=False, condition="realistic")
    subtasks = result["subtasks"]
    assert subtasks.index("move_can_aside") < subtasks.index("approach_button"), subtasks
    assert result["success"], (result["status"], result["reason"], result["metrics"])
