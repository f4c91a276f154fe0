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

from common.contracts.outcome import Regrounding
from common.contracts.program import Program
from common.contracts.robot import RobotState
from services.sim_robot.scenes import SCENES, parts
from services.sim_robot.scenes.sweep import DUSTPAN_HALF, RAMP_OUTER_X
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


class _PieceAtTheLipCorner:
    """A re-observation point that, where the finishing strokes begin, puts a trash piece in
    front of a corner of the dustpan's lip, where a slanting stroke can leave one (realistic
    dev seeds 40000 and 40019 left pieces 2–4 cm out, 7.5–8.8 cm beside the axis), and goes
    on with the program as it was."""

    def __init__(self, robot: SimRobot, lateral_m: float) -> None:
        self.robot, self.lateral_m = robot, lateral_m
        self.placed = False

    def reground(
        self, step: int, state: RobotState, program: Program, held: tuple[str, ...]
    ) -> tuple[Program | None, Regrounding]:
        del held
        if not self.placed and program.steps[step].name.endswith("_left_corner"):
            scene = self.robot.scene
            half = float(scene.model.geom("trash_1_geom").size[0])
            local = [RAMP_OUTER_X - 0.005, self.lateral_m, half + 0.002]
            spot = parts.local_to_world(scene.data, "dustpan", local)
            parts.teleport(scene.model, scene.data, "trash_1", spot)
            self.placed = True
        return None, Regrounding(step=step, time_s=state.time_s)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_a_piece_left_at_a_corner_of_the_lip_is_gathered_and_pushed_in(robot, side):
    """After the strokes, the brush sweeps along the front of the lip from outside each
    corner to its middle and pushes what it gathered in: a piece beside the straight push in,
    in front of the side wall's end, ends inside."""
    corner = _PieceAtTheLipCorner(robot, side * (DUSTPAN_HALF[1] - 0.01))
    result = run_one(robot, "sweep", 0, 0, truth=False, regrounder=corner)
    assert corner.placed, result["subtasks"]
    assert result["metrics"]["trash_1_inside"], (result["status"], result["reason"])
    assert result["success"], (result["status"], result["reason"], result["metrics"])


@pytest.mark.parametrize("seed", [44007, 44009])
def test_a_cut_reaches_the_board_where_the_knife_edge_is_measured_low(robot, seed):
    """Realistic seeds 44007 and 44009: the held knife's edge is measured about a centimetre
    off. Driving that edge to 4 mm under the dough stopped the real blade above the board
    (cut fraction 0); pushing down until the board stops the blade cuts through, and the
    step converges instead of timing out against the board."""
    result = run_one(robot, "cut", seed, 0, truth=False, condition="realistic")
    assert result["status"] == "completed", result["reason"]
    assert result["metrics"]["cut_fraction"] >= 0.8, result["metrics"]
