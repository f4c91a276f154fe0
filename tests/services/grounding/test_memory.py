"""A scene's point cloud is freed as soon as its last user lets go: grounding leaves no
reference cycle through it (a cycle kept megabytes per observation alive until Python's
cyclic collector happened to run, and the grounding service grew by hundreds of MB over a
soak). Real MuJoCo renders, the heuristic agents' skills."""

from __future__ import annotations

import gc
import weakref

import pytest

from common.lib.perception.pointcloud import SceneCloud
from common.runtime.scene_views import as_seen
from common.runtime.settings import load_settings
from services.agents.heuristic.decomposer import decompose
from services.agents.heuristic.skill_generator import generate
from services.grounding.grounder import GroundingContext
from services.grounding.vision import VisionModule
from services.sim_robot.scenes import SCENES

# the scenes whose grounding measures containers, supports and piles
SCENES_WITH_CONTAINERS = ("ball_basket", "pour", "sweep", "separate_objects")


@pytest.mark.parametrize("scene", SCENES_WITH_CONTAINERS)
def test_a_grounded_scene_cloud_is_freed_by_reference_counting_alone(renders, scene):
    settings = load_settings()
    observation = as_seen(renders.get(scene, 1).observation, settings.robot.table_z_m)
    instruction = SCENES[scene].instructions[0]
    skill = generate(instruction, observation, decompose(instruction, observation))
    vision = VisionModule(settings.grounding)
    gc.collect()
    gc.disable()
    try:
        cloud = SceneCloud(observation)
        context = GroundingContext(observation, scene=cloud)
        grounded = vision.ground(skill, context.fresh())
        assert grounded.grounding.keypoints
        assert cloud.memo, "the grounding computed nothing from the cloud"
        freed = weakref.ref(cloud)
        del cloud, context, grounded
        assert freed() is None, "a reference cycle keeps the scene cloud alive"
    finally:
        gc.enable()
