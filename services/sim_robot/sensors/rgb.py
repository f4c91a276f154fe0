"""The colour camera of the ``realistic`` condition and its lighting, per seed.

* :class:`RgbModel`: exposure gain and white-balance gains (drawn per seed), then sensor
  noise σ(I) = sqrt(read² + shot·I) in digital numbers (DN) of the 8-bit image, rounded and
  clipped. Input and output: uint8 (H, W, 3).
* :func:`sample_lights`: the key and fill lights' positions (base frame, m) and diffuse
  intensities around the nominal ones (``world.base_world_spec``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from services.sim_robot.sensors.noise import standard_normal

EXPOSURE_JITTER = 0.15
WHITE_BALANCE_JITTER = 0.06


@dataclass(frozen=True)
class RgbModel:
    """Exposure gain, per-channel white-balance gains and noise of the colour sensor."""

    exposure: float = 1.0
    white_balance: tuple[float, float, float] = (1.0, 1.0, 1.0)
    read_noise_dn: float = 1.5
    shot_noise_dn: float = 0.08

    def apply(self, rgb: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The sensor's uint8 image for the rendered ``rgb`` (uint8 H×W×3)."""
        gain = self.exposure * np.asarray(self.white_balance, dtype=np.float32)
        signal = rgb.astype(np.float32) * gain
        sigma = np.sqrt(self.read_noise_dn**2 + self.shot_noise_dn * np.maximum(signal, 0.0))
        noisy = signal + sigma * standard_normal(rng, signal.shape)
        return np.clip(np.rint(noisy), 0, 255).astype(np.uint8)


def sample_rgb_model(rng: np.random.Generator) -> RgbModel:
    """Exposure ±15% and white balance ±6% per channel."""
    exposure = 1.0 + float(rng.uniform(-EXPOSURE_JITTER, EXPOSURE_JITTER))
    balance = 1.0 + rng.uniform(-WHITE_BALANCE_JITTER, WHITE_BALANCE_JITTER, 3)
    return RgbModel(exposure=exposure, white_balance=tuple(float(b) for b in balance))


@dataclass(frozen=True)
class Light:
    """A directional spot: position and direction (base frame), diffuse intensity (0..1)."""

    name: str
    position_m: tuple[float, float, float]
    direction: tuple[float, float, float]
    diffuse: float
    cast_shadow: bool


NOMINAL_LIGHTS = (
    Light("key_light", (0.6, -0.4, 2.0), (-0.1, 0.2, -1.0), 0.7, True),
    Light("fill_light", (1.5, 0.5, 1.5), (-1.0, -0.3, -1.0), 0.35, False),
)
LIGHT_TARGET_M = np.array([0.5, 0.0, 0.0])  # lights aim at the middle of the workspace


def sample_lights(rng: np.random.Generator) -> tuple[Light, ...]:
    """The nominal lights moved by ±0.4 m (x, y) and ±0.3 m (z), aimed at the workspace,
    with intensities × 0.6–1.3."""
    lights = []
    for light in NOMINAL_LIGHTS:
        position = np.asarray(light.position_m) + rng.uniform([-0.4, -0.4, -0.3], [0.4, 0.4, 0.3])
        direction = LIGHT_TARGET_M - position
        direction /= np.linalg.norm(direction)
        diffuse = light.diffuse * float(rng.uniform(0.6, 1.3))
        lights.append(
            Light(
                light.name,
                tuple(float(p) for p in position),
                tuple(float(d) for d in direction),
                min(diffuse, 1.0),
                light.cast_shadow,
            )
        )
    return tuple(lights)
