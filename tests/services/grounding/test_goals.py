"""Subtask goals seen in a view (services.grounding.goals), and named by a re-grounding, on
real MuJoCo renders of the sweep scene."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.robot import ResetRequest, StepRequest
from common.contracts.skill import Goal
from common.runtime.settings import load_settings
from services.agents.heuristic.decomposer import decompose
from services.agents.heuristic.skill_generator import generate
from services.grounding.goals import goal_holds, inside
from services.grounding.grounder import GroundingContext
from services.grounding.vision import VisionModule
from services.sim_robot.scenes import parts
from services.sim_robot.scenes.sweep import DUSTPAN_HALF
from services.sim_robot.sim import SimRobot, home_command

INSTRUCTION = "Sweep the trash into the dustpan"


@pytest.fixture
def robot():
    with SimRobot() as sim:
        sim.reset(ResetRequest(scene="sweep", seed=3))
        yield sim


def view_after_moving(robot, body: str, local: list[float]) -> GroundingContext:
    """The view once ``body`` lies at ``local`` (the dustpan's frame, m) and has settled."""
    parts.teleport(
        robot.model, robot.data, body, parts.local_to_world(robot.data, "dustpan", local)
    )
    robot.step(StepRequest(command=home_command(), duration_s=0.3))
    return GroundingContext(robot.observe())


def trash_labels(context: GroundingContext) -> list[str]:
    return sorted(label for label in set(context.scene.labels.values()) if "trash" in label)


def test_a_piece_is_inside_the_dustpan_only_within_its_walls(robot):
    start = GroundingContext(robot.observe())
    assert not any(inside(start.scene, label, "dustpan") for label in trash_labels(start))
    in_pan = view_after_moving(robot, "trash_1", [0.0, 0.0, 0.02])
    assert [inside(in_pan.scene, label, "dustpan") for label in trash_labels(in_pan)].count(
        True
    ) == 1
    # on the ramp in front of the open lip: not yet in
    on_ramp = view_after_moving(robot, "trash_1", [DUSTPAN_HALF[0] + 0.02, 0.0, 0.02])
    assert not any(inside(on_ramp.scene, label, "dustpan") for label in trash_labels(on_ramp))


def test_a_goal_does_not_hold_for_an_object_not_found_or_held(robot):
    context = view_after_moving(robot, "trash_1", [0.0, 0.0, 0.02])
    label = next(
        label for label in trash_labels(context) if inside(context.scene, label, "dustpan")
    )
    goal = Goal(relation="inside", object="the piece", place="the pan")
    assert goal_holds(context.scene, goal, {"the piece": label, "the pan": "dustpan"})
    assert not goal_holds(context.scene, goal, {"the piece": None, "the pan": "dustpan"})
    assert not goal_holds(context.scene, goal, {"the pan": "dustpan"})


def test_a_regrounding_names_the_subtasks_whose_piece_is_already_in(robot):
    first = robot.observe()
    decomposition = decompose(INSTRUCTION, first)
    skill = generate(INSTRUCTION, first, decomposition)
    vision = VisionModule(load_settings().grounding)
    before = GroundingContext(first)
    previous = vision.ground(skill, before).grounding
    goals = {s.name: s.goal for s in decomposition.subtasks if s.goal is not None}
    pieces = sorted({goal.object for goal in goals.values()})
    assert len(pieces) >= 2 and {goal.place for goal in goals.values()} == {"dustpan"}
    # the piece the plan sweeps first, pushed into the dustpan by another's stroke
    piece = next(iter(goals.values())).object
    body = _body_of(robot, before, piece)
    after = view_after_moving(robot, body, [0.0, 0.0, 0.02])
    result = vision.reground(
        skill,
        after,
        previous,
        sorted(str(f) for f in skill.features()),
        keep_objects=["brush"],
        made_from=1,
        view={1: before, 2: after}.__getitem__,
        names=before,
        goals=goals,
        watch={*pieces, "dustpan"},
    ).grounding
    expected = [name for name, goal in goals.items() if goal.object == piece]
    assert result.goals_met == expected and len(expected) == 4


def _body_of(robot, context: GroundingContext, label: str) -> str:
    """The scene body nearest the label's points."""
    centre = np.median(context.scene.object(label).points, axis=0)
    bodies = [f"trash_{i}" for i in range(1, 5) if _exists(robot, f"trash_{i}")]
    return min(bodies, key=lambda b: np.linalg.norm(parts.body_pos(robot.data, b) - centre))


def _exists(robot, body: str) -> bool:
    try:
        parts.body_pos(robot.data, body)
    except (KeyError, ValueError):
        return False
    return True
