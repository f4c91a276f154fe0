"""One seed's sensing rig of the ``realistic`` condition and the detector's vocabulary.

The rig of a (scene, seed) draws from its own stream ``[seed, RIG_STREAM, crc32(scene)]``,
so the scene's own randomisation (``Scene.rng``) is the same in both conditions. Frame noise
draws from ``[seed, RIG_STREAM, crc32(scene), 1, frame]``: the n-th observation after a
reset is reproducible.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

from services.sim_robot.sensors.camera import CameraMount, sample_mount
from services.sim_robot.sensors.depth import DepthModel
from services.sim_robot.sensors.detector import COLOUR_NAMES, DetectorModel, sample_detector
from services.sim_robot.sensors.rgb import Light, RgbModel, sample_lights, sample_rgb_model

RIG_STREAM = 0x5E45

CATEGORY_WORDS = {
    "toy block": "block",
    "letter block": "block",
    "soda can": "can",
    "rubber duck": "duck",
    "phone base": "phone",
    "start button": "button",
    "other bolt": "bolt",
}
"""Scene labels (after dropping colour words, letters and numbers) → the detector's word."""

SPECULAR_CATEGORIES = frozenset({"can", "knife", "bolt", "nut"})
"""Shiny surfaces where an active-stereo camera loses the pattern (holes in depth)."""


def category_of(label: str) -> str:
    """The word an open-vocabulary detector is prompted with for a scene label: colour words,
    single letters and numbers dropped (``letter block A`` → ``block``, ``black nut`` →
    ``nut``, ``trash 3`` → ``trash``, ``white bowl`` → ``bowl``)."""
    words = [w for w in label.split() if not (len(w) == 1 or w.isdigit())]
    words = [w for w in words[:-1] if w not in COLOUR_NAMES] + words[-1:]  # "orange" stays
    phrase = " ".join(words)
    return CATEGORY_WORDS.get(phrase, phrase)


@dataclass(frozen=True)
class SensingRig:
    """Everything the realistic condition draws per seed."""

    stream: tuple[int, ...]
    mount: CameraMount
    lights: tuple[Light, ...]
    rgb: RgbModel
    depth: DepthModel
    detector: DetectorModel

    def frame_rng(self, frame: int) -> np.random.Generator:
        """The noise stream of the ``frame``-th observation after the reset."""
        return np.random.default_rng([*self.stream, 1, frame])

    def clutter_rng(self) -> np.random.Generator:
        """The stream the distractors are drawn from."""
        return np.random.default_rng([*self.stream, 2])


def sample_rig(
    scene: str, seed: int, nominal_position_m: np.ndarray, nominal_look_at_m: np.ndarray
) -> SensingRig:
    """Draw the rig of ``scene`` and ``seed`` around the nominal camera pose (base frame, m)."""
    stream = (seed, RIG_STREAM, zlib.crc32(scene.encode()))
    rng = np.random.default_rng(stream)
    mount = sample_mount(rng, nominal_position_m, nominal_look_at_m)
    lights = sample_lights(rng)
    rgb = sample_rgb_model(rng)
    depth = DepthModel(dark_dropout=float(rng.uniform(0.2, 0.6)))
    return SensingRig(stream, mount, lights, rgb, depth, sample_detector(rng))
