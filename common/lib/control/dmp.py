"""Discrete dynamic movement primitives: fit from one demonstration, roll out transformed.

Transformation system (Ijspeert et al. 2013), d dimensions, duration ``T``::

    T² ÿ = α_z (β_z (g − y) − T ẏ) + S f(x)        T ẋ = −α_x x,  x(0) = 1

``f(x) = x · Σ ψ_i(x) w_i / Σ ψ_i(x)`` with Gaussian bases ``ψ_i`` placed uniformly in time.
``S`` is a d×d similarity (rotation · scale) applied to the learned forcing term instead of
the classic per-axis ``(g − y0)`` scaling, so that a shape whose start equals its goal (a
letter O) and a shape turned into any plane both reproduce: rolled out from ``S·y0_demo + c``
to ``S·g_demo + c`` the primitive reproduces ``S·y_demo + c`` exactly (the system is linear).
Starting elsewhere, the same forcing term is blended toward the goal by the attractor — the
usual DMP generalisation to a new start.

Units are those of the demonstration (the shipped demos are unit-sized; see
:mod:`common.lib.control.demos`); time is seconds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from common.contracts.errors import ValidationFailedError

ALPHA_Z = 25.0
BETA_Z = ALPHA_Z / 4.0  # critically damped
ALPHA_X = 4.0  # x(1) = e^-4 ≈ 0.018: the forcing term has faded at the end
_RIDGE = 1e-8


@dataclass(frozen=True)
class Rollout:
    """A reproduced trajectory: times (n,) s, positions (n×d) and velocities (n×d) per s."""

    time_s: np.ndarray
    position: np.ndarray
    velocity: np.ndarray

    def sample(self, elapsed_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Linearly interpolated ``(position, velocity)``; after the end: the goal at rest."""
        t = self.time_s
        if elapsed_s >= t[-1]:
            return self.position[-1].copy(), np.zeros(self.position.shape[1])
        if elapsed_s <= t[0]:
            return self.position[0].copy(), self.velocity[0].copy()
        i = int(np.searchsorted(t, elapsed_s, side="right") - 1)
        w = (elapsed_s - t[i]) / (t[i + 1] - t[i])
        pos = (1.0 - w) * self.position[i] + w * self.position[i + 1]
        vel = (1.0 - w) * self.velocity[i] + w * self.velocity[i + 1]
        return pos, vel


def _critically_damped_step(omega: float, ds: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact one-step map of ``ÿ = ω²(u/ω² − y) − 2ωẏ`` for a constant input u over ``ds``.

    Returns ``Φ`` (2×2) and ``Γ`` (2×1) with ``[y, ẏ]' = Φ [y, ẏ] + Γ u``.
    """
    decay = np.exp(-omega * ds)
    phi = decay * np.array([[1.0 + omega * ds, ds], [-(omega**2) * ds, 1.0 - omega * ds]])
    gamma = np.array([[(1.0 - decay * (1.0 + omega * ds)) / omega**2], [ds * decay]])
    return phi, gamma


def _bases(n_basis: int) -> tuple[np.ndarray, np.ndarray]:
    centers = np.exp(-ALPHA_X * np.linspace(0.0, 1.0, n_basis))
    spacing = np.abs(np.diff(centers))
    spacing = np.append(spacing, spacing[-1])
    widths = 1.0 / (0.6 * spacing) ** 2
    return centers, widths


def _features(phase: np.ndarray, centers: np.ndarray, widths: np.ndarray) -> np.ndarray:
    psi = np.exp(-widths[None, :] * (phase[:, None] - centers[None, :]) ** 2)
    return psi * phase[:, None] / np.maximum(psi.sum(axis=1, keepdims=True), 1e-300)


@dataclass(frozen=True)
class DMP:
    """A fitted primitive: ``weights`` (n_basis × d) in the demonstration's frame."""

    weights: np.ndarray
    centers: np.ndarray
    widths: np.ndarray
    demo_start: np.ndarray
    demo_goal: np.ndarray

    @property
    def dims(self) -> int:
        """Number of dimensions d."""
        return int(self.weights.shape[1])

    @classmethod
    def fit(cls, demo: np.ndarray, n_basis: int = 100) -> DMP:
        """Fit to a demonstration sampled uniformly in time over its (unit) duration.

        ``demo`` is (n×d) with n ≥ 10; it should start and end at rest.
        """
        y = np.asarray(demo, dtype=float)
        if y.ndim != 2 or y.shape[0] < 10 or not np.all(np.isfinite(y)):
            raise ValidationFailedError(
                f"a DMP demonstration is an (n×d) array of finite numbers with n ≥ 10, "
                f"got shape {y.shape}"
            )
        s = np.linspace(0.0, 1.0, y.shape[0])
        yd = np.gradient(y, s, axis=0, edge_order=2)
        ydd = np.gradient(yd, s, axis=0, edge_order=2)
        goal = y[-1]
        target = ydd - ALPHA_Z * (BETA_Z * (goal - y) - yd)
        centers, widths = _bases(n_basis)
        phi = _features(np.exp(-ALPHA_X * s), centers, widths)
        gram = phi.T @ phi + _RIDGE * np.eye(n_basis)
        weights = np.linalg.solve(gram, phi.T @ target)
        return cls(weights, centers, widths, y[0].copy(), goal.copy())

    def forcing(self, phase: np.ndarray) -> np.ndarray:
        """The learned forcing term f(x) at phases ``x`` (n,) → (n×d), demo frame."""
        return _features(np.asarray(phase, dtype=float), self.centers, self.widths) @ self.weights

    def rollout(
        self,
        start: np.ndarray,
        goal: np.ndarray,
        duration_s: float,
        transform: np.ndarray | None = None,
        n_steps: int = 1000,
    ) -> Rollout:
        """Integrate from ``start`` to ``goal`` over ``duration_s`` with forcing ``S f(x)``.

        ``transform`` is ``S`` (d×d, default identity). The linear part is integrated exactly
        (zero-order hold, forcing sampled at each interval's midpoint), in normalised time.
        """
        if duration_s <= 0.0:
            raise ValidationFailedError(f"DMP duration must be > 0 s, got {duration_s}")
        scale = np.eye(self.dims) if transform is None else np.asarray(transform, dtype=float)
        g = np.asarray(goal, dtype=float)
        ds = 1.0 / n_steps
        midpoints = (np.arange(n_steps) + 0.5) * ds
        inputs = self.forcing(np.exp(-ALPHA_X * midpoints)) @ scale.T + ALPHA_Z * BETA_Z * g
        phi, gamma = _critically_damped_step(ALPHA_Z / 2.0, ds)
        state = np.empty((n_steps + 1, 2, self.dims))  # (y, dy/ds) per step
        state[0, 0], state[0, 1] = np.asarray(start, dtype=float), 0.0
        for i in range(n_steps):
            state[i + 1] = phi @ state[i] + gamma * inputs[i]
        return Rollout(
            time_s=np.linspace(0.0, duration_s, n_steps + 1),
            position=state[:, 0],
            velocity=state[:, 1] / duration_s,
        )

    def reproduce(self, duration_s: float = 1.0, n_steps: int = 1000) -> Rollout:
        """Roll out from the demonstration's own start to its own goal."""
        return self.rollout(self.demo_start, self.demo_goal, duration_s, n_steps=n_steps)


def similarity(rotation: np.ndarray, scale: float) -> np.ndarray:
    """The transform ``S = scale · rotation`` for :meth:`DMP.rollout`."""
    return float(scale) * np.asarray(rotation, dtype=float)
