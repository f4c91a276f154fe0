"""The ``ideal`` condition is bit-identical to the simulator before ``realistic`` existed.

The digests below were taken from the simulator at commit f4b4fdf (before the sensing
conditions), with ``MUJOCO_GL=egl`` (Mesa llvmpipe) on the project's test machine: same
settled state (qpos), same render, same segments, same labels, intrinsics and camera pose
for every case. A different GL driver may rasterise differently; the qpos, labels and camera
digests do not depend on it.
"""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from common.contracts.observation import Observation
from common.contracts.robot import ResetRequest
from services.sim_robot.sim import SimRobot

PINNED = {
    ("ball_basket", 0): {
        "rgb": "1b2b04d3710afdb9",
        "depth_m": "9bca6c09bd16d091",
        "segmentation": "997d70ab75b4d8c6",
        "meta": "1e119696d4c78367",
        "qpos": "93a26223663cb696",
    },
    ("ball_basket", 1): {
        "rgb": "597f64a7759a9335",
        "depth_m": "473d40eefb9c1655",
        "segmentation": "93ded7b8754ea8fa",
        "meta": "1e119696d4c78367",
        "qpos": "7b6e51b7a0c13ba3",
    },
    ("separate_objects", 2): {
        "rgb": "09c72ab999a387c4",
        "depth_m": "ac480fb30d2de525",
        "segmentation": "8c30ebfbda60849e",
        "meta": "18600052e3adddfe",
        "qpos": "b3d32a29b586e7ca",
    },
    ("fix_typo", 0): {
        "rgb": "12eba132cff69611",
        "depth_m": "b7c9c7afaab6f2a8",
        "segmentation": "dfb56b509d3aae52",
        "meta": "f21404c877e7ce66",
        "qpos": "098390abacd36415",
    },
    ("unscrew_nut", 1): {
        "rgb": "18407be28558ee5e",
        "depth_m": "c0f4ab988fdf37b8",
        "segmentation": "37575c9c594486eb",
        "meta": "cb4d62471be9a983",
        "qpos": "4b013bb9689a630c",
    },
}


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


@pytest.mark.parametrize("request_kwargs", [{}, {"condition": "ideal"}], ids=["default", "ideal"])
def test_ideal_observation_is_bit_identical_to_the_pinned_digests(request_kwargs):
    with SimRobot() as robot:
        for (scene, seed), expected in PINNED.items():
            robot.reset(ResetRequest(scene=scene, seed=seed, **request_kwargs))
            assert digest(robot.observe(), robot.data.qpos) == expected, f"{scene}/{seed}"
