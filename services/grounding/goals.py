"""Whether a subtask's goal already holds in a view.

Re-grounding while a program runs checks the goals of the remaining subtasks
(:class:`~common.contracts.skill.Goal`) in the new view, so that the executor can skip work
the world has done already: a trash piece an earlier stroke pushed into the dustpan needs no
stroke of its own (one run from inside the dustpan drives the brush into its back wall).

The check is conservative — a goal it cannot see holds does not hold: an object not found, a
container whose rim is not seen, an object held by the gripper.
"""

from __future__ import annotations

import numpy as np

from common.contracts.errors import GroundingError
from common.contracts.skill import Goal
from common.lib.perception.pointcloud import SceneCloud
from services.grounding.containers import Container
from services.grounding.objects import ObjectView

INSIDE_SHARE = 0.95
"""Share of an object's points that must lie within the opening: the rest may be flying
pixels at its edges or a dilated mask's rim."""


def inside(scene: SceneCloud, item: str, container: str) -> bool:
    """All of ``item`` (but :data:`INSIDE_SHARE`) within ``container``'s opening rectangle
    (base-frame xy) and its median height below the rim."""
    try:
        points = scene.object(item).points
        view = ObjectView(scene, container)
        opening = scene.memoised(("container", container), lambda: Container(view)).opening
    except GroundingError:
        return False
    if not len(points):
        return False
    local = opening.rect.local(points[:, :2])
    within = np.all(np.abs(local) <= opening.rect.half, axis=1)
    return bool(within.mean() >= INSIDE_SHARE and np.median(points[:, 2]) < opening.rim_z)


def goal_holds(scene: SceneCloud, goal: Goal, labels: dict[str, str | None]) -> bool:
    """Whether ``goal`` holds in ``scene``; ``labels`` gives each of its objects' label in
    this view (None: not found, or held)."""
    item, place = labels.get(goal.object), labels.get(goal.place)
    if item is None or place is None:
        return False
    assert goal.relation == "inside"
    return inside(scene, item, place)
