"""An active-stereo depth camera of the RealSense D435 class, applied to a rendered depth map.

Input and output: float32 (H, W) metres along the optical axis, 0 = no return (invalid).
Effects, in the order applied:

1. **Flying pixels**: at a depth discontinuity (a jump > ``edge_jump_m`` to a 4-neighbour) a
   fraction ``flying_fraction`` of the edge pixels take a depth between the near and the far
   side (the stereo matcher's window straddles the edge).
2. **Stereo shadow**: pixels the second imager (``baseline_m`` to the image right) cannot see
   behind a nearer edge are invalid: a band just left of each near object's left edge,
   ``f·b·(1/z_near − 1/z_far)`` pixels wide (as a D435's shadows, left of objects).
3. **Noise**: Gaussian, σ(z) = ``sigma_base_m`` + ``sigma_quad_per_m`` · z² (≈ 1 mm at
   0.5 m, ≈ 4 mm at 1.2 m).
4. **Holes on dark or specular surfaces**: a seeded fraction ``dark_dropout`` of those pixels
   is invalid, in blobs of about ``hole_cell_px`` pixels.
5. **Quantisation** to ``quantum_m`` (1 mm) and the range limits ``[min_range_m,
   max_range_m]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from services.sim_robot.sensors.noise import standard_normal

DARK_LUMA = 0.12  # rgb luminance (0..1) below which the projector's pattern is lost


@dataclass(frozen=True)
class DepthModel:
    """Parameters of the depth camera (m, pixels); ``dark_dropout`` is drawn per seed."""

    sigma_base_m: float = 0.00037
    sigma_quad_per_m: float = 0.00252
    quantum_m: float = 0.001
    baseline_m: float = 0.05
    edge_jump_m: float = 0.02
    flying_fraction: float = 0.5
    dark_dropout: float = 0.4
    hole_cell_px: int = 6
    min_range_m: float = 0.2
    max_range_m: float = 3.0

    def sigma_m(self, depth_m: np.ndarray | float) -> np.ndarray | float:
        """Noise standard deviation (m) at depth ``depth_m`` (m)."""
        return self.sigma_base_m + self.sigma_quad_per_m * np.square(depth_m)

    def apply(
        self,
        depth_m: np.ndarray,
        rgb: np.ndarray,
        focal_px: float,
        rng: np.random.Generator,
        specular: np.ndarray | None = None,
    ) -> np.ndarray:
        """The sensor's depth (float32 m, 0 = invalid) for the rendered ``depth_m``.

        ``rgb`` (uint8 H×W×3) marks dark surfaces; ``specular`` (bool H×W) shiny ones.
        """
        valid = depth_m > 0
        z = depth_m.astype(np.float64)
        z = flying_pixels(z, valid, self.edge_jump_m, self.flying_fraction, rng)
        shadow = stereo_shadow(z, valid, focal_px * self.baseline_m)
        z = z + standard_normal(rng, z.shape) * self.sigma_m(z)
        luma = rgb.astype(np.float32) @ np.array([0.299, 0.587, 0.114], np.float32) / 255.0
        poor = luma < DARK_LUMA
        if specular is not None:
            poor |= specular
        holes = poor & blob_mask(z.shape, self.dark_dropout, self.hole_cell_px, rng)
        z = np.round(z / self.quantum_m) * self.quantum_m
        out_of_range = (z < self.min_range_m) | (z > self.max_range_m)
        z[~valid | shadow | holes | out_of_range] = 0.0
        return z.astype(np.float32)


def flying_pixels(
    z: np.ndarray, valid: np.ndarray, jump_m: float, fraction: float, rng: np.random.Generator
) -> np.ndarray:
    """Depth with a ``fraction`` of the discontinuity pixels moved between near and far."""
    padded = np.pad(np.where(valid, z, -np.inf), 1, mode="edge")
    far = np.maximum(  # invalid neighbours (no return) do not make an edge
        np.maximum(padded[:-2, 1:-1], padded[2:, 1:-1]),
        np.maximum(padded[1:-1, :-2], padded[1:-1, 2:]),
    )
    rows, cols = np.nonzero(valid & (far - z > jump_m))
    pick = rng.random(len(rows)) < fraction
    rows, cols = rows[pick], cols[pick]
    out = z.copy()
    near_m, far_m = z[rows, cols], far[rows, cols]
    out[rows, cols] = near_m + rng.uniform(0.1, 0.9, size=len(rows)) * (far_m - near_m)
    return out


def stereo_shadow(z: np.ndarray, valid: np.ndarray, focal_baseline_px_m: float) -> np.ndarray:
    """Pixels hidden from a second imager ``focal_baseline_px_m / f`` metres to the right.

    A pixel at column u with disparity d = f·b/z appears at u − d in the second image; it is
    occluded when a pixel to its right lands at or left of that (min over u' > u of u' − d').
    """
    width = z.shape[1]
    disparity = np.where(valid, focal_baseline_px_m / np.where(valid, z, 1.0), 0.0)
    shifted = np.arange(width)[None, :] - disparity
    # min over columns strictly to the right, by a reversed running minimum
    right_min = np.minimum.accumulate(shifted[:, ::-1], axis=1)[:, ::-1]
    right_min = np.concatenate([right_min[:, 1:], np.full((z.shape[0], 1), np.inf)], axis=1)
    return valid & (right_min < shifted - 0.5)


def blob_mask(
    shape: tuple[int, int], fraction: float, cell_px: int, rng: np.random.Generator
) -> np.ndarray:
    """A boolean mask covering about ``fraction`` of the image in ``cell_px``-sized blobs."""
    cells = (shape[0] // cell_px + 2, shape[1] // cell_px + 2)
    coarse = rng.random(cells) < fraction
    fine = np.repeat(np.repeat(coarse, cell_px, axis=0), cell_px, axis=1)
    dy, dx = rng.integers(0, cell_px, size=2)
    return fine[dy : dy + shape[0], dx : dx + shape[1]]
