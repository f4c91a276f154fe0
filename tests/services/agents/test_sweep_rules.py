"""The sweep rules around tall things: where something taller than a piece stands where
the brush would come down behind it, the brush comes down around the piece instead; where
something tall stands on the brush's way to a piece, it arrives over it. In ``ideal`` (no
distractors) the strokes stay on the line from the dustpan's lip."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from common.contracts.robot import ResetRequest
from common.lib.perception.burst import fuse_burst, take_burst
from common.lib.perception.instances import name_instances
from common.lib.perception.words import slug
from common.runtime.scene_views import as_seen
from common.runtime.settings import load_settings
from services.agents.heuristic.measure import SceneMeasure
from services.sim_robot.sim import SimRobot
from tests.services.agents.scenes import RenderedScene
from tests.services.agents.test_heuristic_agents import run_roles

INSTRUCTION = "Sweep the trash into the dustpan"


def _run(seed: int, condition: str):
    robot = SimRobot()
    reply = robot.reset(ResetRequest(scene="sweep", seed=seed, condition=condition))
    observation = name_instances(robot.observe())
    scene = RenderedScene("sweep", seed, observation, reply.robot_state, (INSTRUCTION,), None)
    _, skill, parameters = run_roles(INSTRUCTION, scene)
    model, data = robot._loaded()
    tall = []
    for body in range(model.nbody):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body) or ""
        if name.startswith("distractor") and data.xpos[body][2] > 0.06:  # stands > 12 cm
            tall.append(np.array(data.xpos[body][:2]))
    values = {name: value.value for name, value in parameters.values.items()}
    keypoints = robot.scene.ground_truth_keypoints()
    pieces = [k for k in keypoints if k.startswith("trash_")]
    measure = SceneMeasure(observation)
    for label in measure.labels:  # each detected piece at the scene's nearest piece
        if "trash" in label:
            at = measure.size(label).footprint_center
            near = min(pieces, key=lambda k: float(np.linalg.norm(keypoints[k][:2] - at)))
            keypoints[f"{slug(label)}_body_center"] = keypoints[near]
    return skill, values, keypoints, tall


@pytest.mark.parametrize("seed", [0, 1])
def test_ideal_strokes_stay_on_the_line_from_the_lip(seed):
    _, values, _, _ = _run(seed, "ideal")
    for name, value in values.items():
        if name.startswith(("stroke_aside_", "stroke_turn_")):
            assert value == 0.0, name
        if name.startswith("sweep_hover_"):
            assert value == pytest.approx(0.05), name


def _face(values, keypoints, slug):
    """The brush face's middle and its unit direction along its length (world xy)."""
    lip = keypoints["dustpan_lip_center"][:2]
    piece = keypoints[f"{slug}_body_center"][:2]
    away = (piece - lip) / np.linalg.norm(piece - lip)
    aside = np.array([-away[1], away[0]])
    spot = piece + values[f"behind_{slug}"] * away + values[f"stroke_aside_{slug}"] * aside
    turn = values[f"stroke_turn_{slug}"]
    pinch = math.atan2(away[1], away[0]) + turn
    return spot, np.array([-math.sin(pinch), math.cos(pinch)])


def test_the_brush_comes_down_clear_of_a_tall_bottle_behind_a_piece():
    """Realistic dev seed 2004: a bottle stands a few centimetres behind a piece (the
    straight line from the lip brought the brush down on it)."""
    _, values, keypoints, tall = _run(2004, "realistic")
    assert tall
    turned = [n for n, v in values.items() if n.startswith("stroke_aside_") and v != 0.0]
    assert turned
    for name in turned:
        piece = name.removeprefix("stroke_aside_")
        spot, length = _face(values, keypoints, piece)
        for bottle in tall:
            along = float(np.clip((bottle - spot) @ length, -0.06, 0.06))
            gap = float(np.linalg.norm(bottle - (spot + along * length)))
            # the bottle's radius (3 cm) and the bristles' half width
            assert gap > 0.04, (piece, gap)


def test_the_first_approach_passes_over_a_tall_bottle_on_its_way():
    """Realistic dev seed 2046: a bottle stands between the brush and the first piece."""
    skill, values, _, tall = _run(2046, "realistic")
    assert tall
    first = next(step for step in skill.steps if step.subtask.startswith("approach_behind_"))
    hover = [c for c in first.controllers if str(getattr(c, "offset", "")).startswith("$sweep")]
    assert hover
    assert values[str(hover[0].offset)[1:]] > 0.15


def test_no_gathering_starts_where_a_bottle_lies_outside_the_lip_corner():
    """Realistic dev seed 40019, seen as the pipeline sees it (a fused burst): a bottle lies
    on its side outside the dustpan's right corner (the brush came down on it and stalled the
    approach). The right-hand gathering starts where it ends (none there: the brush cannot
    come down outside that side wall, and inside its line lies what the strokes left in front
    of the lip), and the brush arrives there over the bottle; the left-hand one starts
    outside the side wall as planned."""
    robot = SimRobot()
    reply = robot.reset(ResetRequest(scene="sweep", seed=40019, condition="realistic"))
    view = as_seen(fuse_burst(take_burst(robot.observe)), load_settings().robot.table_z_m)
    scene = RenderedScene("sweep", 40019, view, reply.robot_state, (INSTRUCTION,), None)
    _, _, parameters = run_roles(INSTRUCTION, scene)
    values = {name: value.value for name, value in parameters.values.items()}
    assert values["gather_start_right"] == values["gather_end"]
    assert "no gathering" in parameters.values["gather_start_right"].rationale
    assert values["gather_start_left"] > values["gather_end"] + 0.08
    assert values["gather_hover_right"] > 0.1  # the bottle lies about 6 cm high
    assert values["gather_hover_left"] == pytest.approx(0.05, abs=0.02)
