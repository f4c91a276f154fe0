"""Scene facts on rendered scenes (real MuJoCo): the artifact carries the measurer's extents
exactly, through the bus encoding, and the rules read from it what they measured before."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.codec import decode, encode
from common.contracts.robot import ResetRequest
from common.contracts.scene import MeasuredScene
from common.lib.perception.extents import object_extents
from common.lib.perception.pointcloud import SceneCloud
from common.lib.perception.scene_measure import extents_of, measure_scene
from services.agents.heuristic.decomposer import decompose
from services.agents.heuristic.parameter_setter import assign
from services.agents.heuristic.skill_generator import generate
from services.sim_robot.sim import SimRobot

SCENES = ("phone_call", "sweep")
"""A handset lying on its base (the base's footprint covers what it hides) and a brush in
the gripper (the held object)."""


@pytest.fixture(scope="module")
def views():
    out = {}
    with SimRobot() as robot:
        for scene in SCENES:
            robot.reset(ResetRequest(scene=scene, seed=5, condition="realistic"))
            out[scene] = (robot.observe(), robot.scene.instructions[0])
    return out


def _sent(facts: MeasuredScene) -> MeasuredScene:
    payload, encoding = encode(facts)
    return decode(payload, encoding, MeasuredScene)


def test_the_artifact_gives_back_every_objects_extents_bit_for_bit(views):
    for scene, (observation, _) in views.items():
        cloud = SceneCloud(observation)
        facts = _sent(measure_scene(cloud))
        assert facts.objects, scene
        assert not {o.label for o in facts.objects} & {"table", "robot"}
        for measured in facts.objects:
            again, direct = extents_of(measured), object_extents(cloud, measured.label)
            for name in ("top_z", "bottom_z", "support_z", "width_m", "width_yaw", "length_m"):
                assert getattr(again, name) == getattr(direct, name), (scene, measured.label)
            assert np.array_equal(again.footprint.axes, direct.footprint.axes)
            assert np.array_equal(again.center, direct.center)
            assert again.hidden_by == direct.hidden_by
            assert measured.underside_z == direct.underside_z


def test_the_held_object_and_what_lies_on_another_are_named(views):
    sweep = measure_scene(SceneCloud(views["sweep"][0]))
    assert sweep.held == "brush"
    assert [o.label for o in sweep.objects if o.held] == ["brush"]
    phone = measure_scene(SceneCloud(views["phone_call"][0]))
    assert any(o.hidden_by for o in phone.objects), phone.summary(detail=True)
    assert "held in the gripper" in sweep.lines() and "holding brush" in sweep.summary()


def test_the_rules_set_the_same_values_from_the_artifact_as_from_the_depth(views):
    for scene, (observation, instruction) in views.items():
        cloud = SceneCloud(observation)
        facts = _sent(measure_scene(cloud))
        decomposition = decompose(instruction, observation)
        skill = generate(instruction, observation, decomposition)
        assert generate(instruction, observation, decomposition, facts=facts) == skill
        from_depth = assign(instruction, observation, skill)
        from_facts = assign(instruction, observation, skill, facts=facts)
        assert from_facts.values == from_depth.values, scene
