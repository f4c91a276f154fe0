"""The simulated task suite (DESIGN §8): the paper's 14 tasks, their instructions and the
paper's real-robot results, as the benchmark and the simulator share them.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

from common.contracts.errors import ConfigError, did_you_mean


@dataclass(frozen=True)
class TaskSpec:
    """One task: its scene id, the paper's instruction, and the paper's success rates (%)
    on the real robot over 20 trials (zero-shot, one-success)."""

    scene: str
    instruction: str
    paper_zero_shot: float
    paper_one_success: float
    title: str


_TASKS = (
    TaskSpec("ball_basket", "Put the ball into the basket", 85, 90, "Ball → basket"),
    TaskSpec("cube_drawer", "Put the cube into the drawer", 85, 100, "Cube → drawer"),
    TaskSpec("phone_call", "Pick up the phone call", 75, 100, "Phone call"),
    TaskSpec("iron_tie", "Iron the tie", 75, 85, "Iron tie"),
    TaskSpec(
        "separate_objects",
        "Put the fruits into the white bowl, the others into the pink container",
        75,
        85,
        "Separate objects",
    ),
    TaskSpec("close_drawer", "Close the drawer", 65, 90, "Close drawer"),
    TaskSpec("pour", "Grasp the cup by the handle and gently pour into the box", 55, 80, "Pour"),
    TaskSpec(
        "ball_basket_obstacle", "Put the ball into the basket", 80, 95, "Ball → basket (wall)"
    ),
    TaskSpec("erase_scribble", "Erase the red scribble", 80, 100, "Erase scribble"),
    TaskSpec("microwave", "Start the microwave", 75, 100, "Microwave"),
    TaskSpec("fix_typo", "Fix the typo", 75, 85, "Fix typo"),
    TaskSpec("unscrew_nut", "Unscrew the black nut", 75, 90, "Unscrew nut"),
    TaskSpec("cut", "Cut the dough with the knife in hand", 75, 90, "Cut dough"),
    TaskSpec("sweep", "Sweep the trash into the dustpan", 60, 80, "Sweep"),
)

TASKS: MappingProxyType[str, TaskSpec] = MappingProxyType({t.scene: t for t in _TASKS})
"""Scene id → task, in the paper's order."""

PAPER_AVERAGE_ZERO_SHOT = 73.9
PAPER_AVERAGE_ONE_SUCCESS = 90.7
PAPER_BEST_BASELINE = ("CaP-Primitive", 42.5)


def task(scene: str) -> TaskSpec:
    """The task of a scene id; unknown ids list the suite."""
    if scene not in TASKS:
        raise ConfigError(f"unknown task {scene!r}" + did_you_mean(scene, TASKS))
    return TASKS[scene]


def select_tasks(spec: str) -> list[TaskSpec]:
    """``"all"`` or a comma-separated list of scene ids → tasks, in suite order."""
    if spec.strip() in ("", "all"):
        return list(_TASKS)
    names = [n.strip() for n in spec.split(",") if n.strip()]
    for name in names:
        task(name)
    return [t for t in _TASKS if t.scene in names]
