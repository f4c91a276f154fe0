"""Strict-priority composition of objectives into one TCP command (DESIGN §6).

:func:`compose` takes the objectives of one tick, highest priority first, and returns a
:class:`TaskCommand`:

1. **Force rows** (ForceConstant) are orthonormalised in priority order into the force
   subspace ``D``; a row (nearly) inside the span of higher ones is dropped — the higher wins.
   Their directions leave motion control: the translational stack starts from the projector
   ``N₀ = I − DᵀD``.
2. **Rotational stack** → angular velocity ``ω`` (rad/s), from ``N₀ = I``.
3. **Translational stack** → TCP linear velocity ``v`` (m/s). A row on a point off the TCP
   (lever arm ``r``, e.g. a held tool's tip) constrains ``v + ω × r``; with ``ω`` known from
   step 2 its desired rate becomes ``b − A (ω × r)``, so the tip tracks its target while the
   tool turns.

Each stack is solved by recursive null-space projection: for objective k with rows ``A_k``
and rates ``b_k``, ``x ← x + (A_k N)⁺_λ (b_k − A_k x)`` and ``N ← N − (A_k N)⁺(A_k N)``. The
projector uses the exact (rank-truncated) pseudo-inverse, so a lower objective can never
change what a higher one achieves; the solution uses a damped pseudo-inverse whose damping is
only active for singular values below ``DAMPING_BAND`` (near-conflicting rows). Directions no
objective claims get zero rate: the set-point holds still there.

Priority is strict inside each stack. Across the stacks, rotation comes first by design, so a
translational objective never overrides a rotational one; a point off the TCP compensates
the rotation through its lever arm and keeps its rate — except in rows that a higher
translational objective already decides, whose value then also absorbs the ``ω × r`` term.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace

import numpy as np

from common.lib.control.objective import GripperAction, Objective
from common.lib.geometry import clip_norm, cross, vector_norm

logger = logging.getLogger(__name__)

RANK_TOLERANCE = 1e-6
"""Singular values below this are treated as zero (no rank)."""

DAMPING_BAND = 0.1
"""Singular values below this get damped (rows within ~6° of a higher-priority span)."""

MAX_DAMPING = 0.05
"""Damping factor λ reached at a singular value of zero."""

FORCE_INDEPENDENCE = 1e-3
"""A force row whose part outside the higher force rows is shorter than this is dropped."""


@dataclass(frozen=True)
class TaskCommand:
    """The composed command of one tick (base frame).

    ``linear_mps``/``angular_radps``: TCP twist. ``force_directions`` (m×3, orthonormal) and
    ``force_n`` (m,): push of the TCP along each. ``gripper``: the highest-priority gripper
    action of the tick, or None; ``gripper_width_m``: where its opening stops (m).
    ``translational_free``/``rotational_free``: projectors onto the directions no objective
    claimed (held still).
    """

    linear_mps: np.ndarray
    angular_radps: np.ndarray
    force_directions: np.ndarray
    force_n: np.ndarray
    gripper: GripperAction | None
    gripper_width_m: float | None
    translational_free: np.ndarray
    rotational_free: np.ndarray


def _damped_inverse_gains(singular: np.ndarray) -> np.ndarray:
    lam2 = np.where(
        singular < DAMPING_BAND, MAX_DAMPING**2 * (1.0 - (singular / DAMPING_BAND) ** 2), 0.0
    )
    return singular / (singular**2 + lam2)


def solve_stack(
    tasks: list[tuple[np.ndarray, np.ndarray]], projector: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Solve a priority stack of ``(A_k, b_k)`` (rows k×3, rates k) within ``projector``.

    Returns ``(x, N)``: the 3-vector solution and the projector onto what is left unclaimed.
    """
    x = np.zeros(3)
    null = projector.copy()
    for rows, rates in tasks:
        if rows.shape[0] == 0:
            continue
        projected = rows @ null
        u, singular, vt = np.linalg.svd(projected, full_matrices=False)
        rank = int(np.sum(singular > RANK_TOLERANCE))
        if rank == 0:
            continue
        u, singular, vt = u[:, :rank], singular[:rank], vt[:rank]
        residual = rates - rows @ x
        x = x + vt.T @ (_damped_inverse_gains(singular) * (u.T @ residual))
        null = null - vt.T @ vt
    return x, null


def force_subspace(objectives: list[Objective]) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal force directions (m×3) and the push (N) along each, priority first.

    The pushes are chosen so that every accepted row ``a_i`` sees ``a_i · F = f_i`` for the
    commanded force vector ``F = Σ g_j d_j``.
    """
    directions: list[np.ndarray] = []
    pushes: list[float] = []
    for objective in objectives:
        for row, force in zip(objective.rows, objective.force_n, strict=True):
            residual = row - sum((row @ d) * d for d in directions) if directions else row
            norm = vector_norm(residual)
            if norm < FORCE_INDEPENDENCE or len(directions) == 3:
                logger.debug("%s: force row dropped (inside higher force rows)", objective.label)
                continue
            direction = residual / norm
            covered = sum(g * (row @ d) for g, d in zip(pushes, directions, strict=True))
            pushes.append((float(force) - covered) / float(row @ direction))
            directions.append(direction)
    if not directions:
        return np.zeros((0, 3)), np.zeros(0)
    return np.array(directions), np.array(pushes)


def compose(objectives: list[Objective]) -> TaskCommand:
    """Compose one tick's objectives (highest priority first) into a :class:`TaskCommand`."""
    force_objectives = [o for o in objectives if o.kind == "force"]
    force_directions, force_n = force_subspace(force_objectives)
    rotational = [(o.rows, o.rates) for o in objectives if o.kind == "rotational"]
    angular, rotational_free = solve_stack(rotational, np.eye(3))
    translational = [
        (o.rows, o.rates - o.rows @ cross(angular, o.lever_arm))
        for o in objectives
        if o.kind == "translational"
    ]
    motion_space = np.eye(3) - force_directions.T @ force_directions
    linear, translational_free = solve_stack(translational, motion_space)
    acting = next((o for o in objectives if o.gripper is not None), None)
    return TaskCommand(
        linear_mps=linear,
        angular_radps=angular,
        force_directions=force_directions,
        force_n=force_n,
        gripper=acting.gripper if acting else None,
        gripper_width_m=acting.gripper_width_m if acting else None,
        translational_free=translational_free,
        rotational_free=rotational_free,
    )


def limit_twist(
    command: TaskCommand, max_speed_mps: float, max_angular_radps: float
) -> TaskCommand:
    """``command`` with its linear and angular velocity norms clipped (direction kept)."""
    return replace(
        command,
        linear_mps=clip_norm(command.linear_mps, max_speed_mps),
        angular_radps=clip_norm(command.angular_radps, max_angular_radps),
    )
