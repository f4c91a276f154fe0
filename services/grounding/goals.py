"""Whether a subtask's goal already holds in a view.

Re-grounding while a program runs checks the goals of the remaining subtasks
(:class:`~common.contracts.skill.Goal`) in the new view, so that the executor can skip work
the world has done already: a trash piece an earlier stroke pushed into the dustpan needs no
stroke of its own (one run from inside the dustpan drives the brush into its back wall).

The check is conservative — a goal it cannot see holds does not hold: an object not found, a
container whose rim is not seen or whose opening seems to have changed size, an object held
by the gripper.
"""

from __future__ import annotations

import numpy as np

from common.contracts.errors import GroundingError
from common.contracts.skill import Goal
from common.lib.perception.pointcloud import SceneCloud
from services.grounding.containers import Container, Opening
from services.grounding.objects import ObjectView

INSIDE_SHARE = 0.95
"""Share of an object's points that must lie within the opening: the rest may be flying
pixels at its edges or a dilated mask's rim."""
SIZE_AGREE_M = 0.015
"""A container's opening measured in a view may differ from its size in an earlier one by
this much per side (m); more, and the view joined something to it (the brush over the
dustpan taken for a wall) or missed part of it."""


def opening_of(scene: SceneCloud, container: str) -> Opening | None:
    """The opening of ``container`` in ``scene``; None when it is not seen as a container."""
    try:
        view = ObjectView(scene, container)
        return scene.memoised(("container", container), lambda: Container(view)).opening
    except GroundingError:
        return None


def inside(scene: SceneCloud, item: str, container: str, reference: Opening | None = None) -> bool:
    """All of ``item`` (but :data:`INSIDE_SHARE`) within ``container``'s opening rectangle
    (base-frame xy) and its median height below the rim; ``reference``: the opening as an
    earlier view measured it, which this view's must match in size (:data:`SIZE_AGREE_M`)."""
    opening = opening_of(scene, container)
    try:
        points = scene.object(item).points
    except GroundingError:
        return False
    if opening is None or not len(points):
        return False
    if reference is not None and np.any(
        np.abs(np.sort(opening.rect.half) - np.sort(reference.rect.half)) > SIZE_AGREE_M
    ):
        return False
    local = opening.rect.local(points[:, :2])
    within = np.all(np.abs(local) <= opening.rect.half, axis=1)
    return bool(within.mean() >= INSIDE_SHARE and np.median(points[:, 2]) < opening.rim_z)


def goal_holds(
    scene: SceneCloud,
    goal: Goal,
    labels: dict[str, str | None],
    earlier: dict[str, tuple[SceneCloud, str]] | None = None,
) -> bool:
    """Whether ``goal`` holds in ``scene``; ``labels`` gives each of its objects' label in
    this view (None: not found, or held), ``earlier`` the view and label each was last
    measured in (the place's size there is the reference of :func:`inside`)."""
    item, place = labels.get(goal.object), labels.get(goal.place)
    if item is None or place is None:
        return False
    assert goal.relation == "inside"
    before = (earlier or {}).get(goal.place)
    reference = opening_of(*before) if before is not None else None
    if before is not None and reference is None:
        return False
    return inside(scene, item, place, reference)
