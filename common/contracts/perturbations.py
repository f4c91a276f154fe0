"""The perturbation suite: scripted disturbances the simulator applies once, mid-run.

The paper grounds features once, before execution; a world that moves afterwards (a pushed
object, a shifted fixture) breaks the plan. Each :class:`Perturbation` moves one scene
object when its trigger first fires, as a person bumping the cell would: ``grasp`` — the
gripper first closes on something; ``near`` — the TCP first comes within ``near_m`` of the
object's bounding spheres. The simulator draws the direction per seed among the horizontal
ones that keep the object inside the reachable table area and do not bring it toward the
gripper (``services/sim_robot/disturbance.py``). A task request names one by ``perturbation``;
``gta2 bench --perturb`` runs the whole suite (documented in ``services/sim_robot/TASKS.md``).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Literal

from common.contracts.errors import ConfigError, did_you_mean

Trigger = Literal["grasp", "near"]


@dataclass(frozen=True)
class Perturbation:
    """One disturbance: which object of which scene moves, when, and by how much.

    ``shift_m`` is a horizontal displacement (m, base frame) and ``turn_deg`` a turn about
    the vertical through the object's origin (degrees, counter-clockwise seen from above).
    A ``removed`` object leaves the cell instead; such perturbations are not in the
    benchmark's :data:`SUITE`.
    """

    name: str
    scene: str
    body: str
    trigger: Trigger
    description: str
    shift_m: float = 0.0
    turn_deg: float = 0.0
    near_m: float = 0.15
    removed: bool = False
    """The object is taken out of the cell (no task can succeed: the run must say why)."""


_SUITE = (
    Perturbation(
        "basket_moved",
        "ball_basket",
        "basket",
        "grasp",
        "the basket is moved 10 cm once the ball is grasped",
        shift_m=0.10,
    ),
    Perturbation(
        "ball_nudged",
        "ball_basket",
        "ball",
        "near",
        "the ball is nudged 5 cm as the gripper comes within 15 cm of it",
        shift_m=0.05,
    ),
    Perturbation(
        "cabinet_shifted",
        "close_drawer",
        "cabinet",
        "near",
        "the cabinet is shifted 5 cm as the gripper comes within 15 cm of it, before the push",
        shift_m=0.05,
    ),
    Perturbation(
        "drawer_moved",
        "cube_drawer",
        "cabinet",
        "grasp",
        "the cabinet with its open drawer is moved 5 cm once the cube is grasped",
        shift_m=0.05,
    ),
    Perturbation(
        "cup_rotated",
        "pour",
        "cup",
        "near",
        "the cup is turned 30° about its axis as the gripper comes within 15 cm of it",
        turn_deg=30.0,
    ),
    Perturbation(
        "board_moved",
        "erase_scribble",
        "whiteboard",
        "near",
        "the whiteboard is moved 3 cm as the eraser comes within 10 cm of it, before wiping",
        shift_m=0.03,
        near_m=0.10,
    ),
    Perturbation(
        "piece_nudged",
        "sweep",
        "trash_1",
        "near",
        "a trash piece is nudged 5 cm as the brush comes within 15 cm of it",
        shift_m=0.05,
    ),
)

_REMOVALS = (
    Perturbation(
        "basket_taken",
        "ball_basket",
        "basket",
        "grasp",
        "the basket is taken out of the cell once the ball is grasped",
        removed=True,
    ),
)

PERTURBATIONS: MappingProxyType[str, Perturbation] = MappingProxyType(
    {p.name: p for p in (*_SUITE, *_REMOVALS)}
)
"""Name → perturbation: the suite's, in order, then the removals."""

SUITE: tuple[Perturbation, ...] = _SUITE
"""What ``gta2 bench --perturb`` runs: every perturbation a run can recover from."""


def perturbation(name: str, scene: str | None = None) -> Perturbation:
    """The perturbation called ``name`` (of ``scene``, if given); a clear error otherwise."""
    if name not in PERTURBATIONS:
        raise ConfigError(
            f"unknown perturbation {name!r}" + did_you_mean(name, PERTURBATIONS),
            hint="list them with 'gta2 bench --help' or in services/sim_robot/TASKS.md",
        )
    found = PERTURBATIONS[name]
    if scene is not None and found.scene != scene:
        valid = [p.name for p in PERTURBATIONS.values() if p.scene == scene]
        raise ConfigError(
            f"perturbation {name!r} disturbs scene {found.scene!r}, not {scene!r}; "
            f"for {scene!r}: {', '.join(valid) or 'none'}"
        )
    return found
