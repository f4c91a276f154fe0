"""The ``ideal`` condition is bit-identical to the simulator before ``realistic`` existed.

The digests in ``ideal_digests.json`` were taken from the simulator at commit f4b4fdf
(before the sensing conditions; a ``git archive`` of that tree, every scene × seeds 0–2)
with ``MUJOCO_GL=egl`` (Mesa llvmpipe) on the project's test machines: same settled state
(qpos), same render, same segments, same labels, intrinsics and camera pose. A different GL
driver may rasterise differently. MuJoCo's arithmetic differs in its last bits between CPUs
(its SIMD paths), and a long settle can end a few ulps apart: each case lists the digests
f4b4fdf's simulator gave on each machine it was run on, and the simulator now must give one
of them (an AMD EPYC with AVX-512 settles the three fix_typo scenes to another qpos than the
machine the digests were first taken on; their renders are the same).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from common.contracts.observation import Observation
from common.contracts.robot import ResetRequest
from services.sim_robot.scenes import SCENES
from services.sim_robot.sim import SimRobot

DIGESTS = Path(__file__).with_name("ideal_digests.json")
"""``scene/seed`` → the digests f4b4fdf's simulator gave (one per machine where they differ),
for the 14 scenes × seeds 0, 1, 2."""
PINNED = {
    (key.split("/")[0], int(key.split("/")[1])): value
    for key, value in json.loads(DIGESTS.read_text()).items()
}
FAST = [(scene, i % 3) for i, scene in enumerate(sorted(SCENES))]  # one seed per scene


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]


def digest(obs: Observation, qpos: np.ndarray) -> dict[str, str]:
    """Short SHA-256 digests of an observation's arrays, its metadata and the world state."""
    out = {
        name: _sha(np.ascontiguousarray(getattr(obs, name)).tobytes())
        for name in ("rgb", "depth_m", "segmentation")
    }
    meta = [sorted(obs.labels.items()), obs.intrinsics.model_dump(), obs.camera_pose.model_dump()]
    out["meta"] = _sha(json.dumps(meta, sort_keys=True).encode())
    out["qpos"] = _sha(qpos.tobytes())
    return out


def _check(cases, **request_kwargs) -> None:
    with SimRobot() as robot:
        for scene, seed in cases:
            robot.reset(ResetRequest(scene=scene, seed=seed, **request_kwargs))
            got = digest(robot.observe(), robot.data.qpos)
            assert got in PINNED[scene, seed], f"{scene}/{seed}"


def test_every_scene_in_ideal_is_bit_identical_to_the_pinned_digests():
    _check(FAST, condition="ideal")


def test_a_request_without_a_condition_is_ideal():
    _check([("ball_basket", 0), ("separate_objects", 2)])


@pytest.mark.slow
def test_every_scene_and_seed_in_ideal_is_bit_identical_to_the_pinned_digests():
    _check(sorted(PINNED), condition="ideal")
