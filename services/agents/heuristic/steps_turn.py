"""Step templates that turn the gripper: unscrewing (turn, let go and turn back) and pouring
(tilt the held cup over the target, then back upright).

Turns are relative to where the gripper is when the step starts (``AxisWaypoint`` with the
control axis as its own reference); positive angles about world z are counter-clockwise seen
from above, which unscrews a right-hand thread.
"""

from __future__ import annotations

from common.contracts.controllers import AxisAlign, AxisWaypoint
from common.lib.perception.words import slug
from services.agents.heuristic.context import SkillContext
from services.agents.heuristic.draft import (
    align,
    gripper,
    keypoint,
    pinch_along,
    point_down,
    turn,
)
from services.agents.heuristic.steps_pick import approach, carry, descend
from services.agents.heuristic.subtasks import ReadSubtask


def _turn_step(ctx: SkillContext, sub: ReadSubtask, angles: str, text: str, first=()) -> None:
    """Turn the gripper about world z through the ``angles`` placeholder, pointing down."""
    d = ctx.draft
    turns = d.param(angles, "angle", text, "scalar_list")
    duration = d.param("turn_duration", "time", "how long one unscrewing stroke takes")
    d.add(sub.name, [*first, turn("world_z", turns), point_down()], duration=duration)


def unscrew_turn(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Turn the grasped nut counter-clockwise (seen from above), gripper pointing down."""
    text = "turn of the gripper per unscrewing stroke (counter-clockwise)"
    _turn_step(ctx, sub, "turn_angles", text)


def unscrew_regrip(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Turn back (clockwise) to grasp again for the next stroke; a subtask that also lets
    go ("release and turn back") opens the gripper as it starts turning."""
    first = (gripper("open"),) if ctx.held is not None else ()
    ctx.held = None
    text = "turn back between strokes (clockwise: negative)"
    _turn_step(ctx, sub, "turn_back_angles", text, first=first)


def _at_handle(ctx: SkillContext, sub: ReadSubtask, stem: str, text: str) -> list:
    """The TCP over the cup's handle (x, y) at the ``<stem>_<cup>`` height over its rim centre,
    pointing down, the pinch across the handle. The rim is the cup's best-measured height (a
    whole ring of points); a handle's measured height errs with what is seen of it, and a few
    millimetres decide whether the palm clears the rim and the pads hold the handle deep. For
    the same reason the TCP's distance from the cup's axis (``handle_reach_<cup>``) is set from
    the cup's measured size, only its direction (and the pinch) from the handle's keypoint:
    pads centred on a keypoint drawn in toward the body close on the cup's wall."""
    label = ctx.object_of(sub)
    if not (ctx.handle_grasp and ctx.grasp_point(label).endswith("handle_center")):
        return []
    handle, rim = keypoint(label, "handle_center"), keypoint(label, "rim_center")
    height = ctx.draft.param(f"{stem}_{slug(label)}", "length", text.format(label=label))
    reach = ctx.draft.param(
        f"handle_reach_{slug(label)}",
        "length",
        f"horizontal distance of the TCP from the {label}'s axis (its rim centre) toward the "
        "handle when grasping it",
    )
    across = f"crossprod(world_z,along({rim},{handle}))"
    return [
        align("eef_tcp", rim, f"crossprod({across},world_z)", reach),
        align("eef_tcp", handle, across, 0.0),
        align("eef_tcp", rim, "world_z", height),
        point_down(),
        pinch_along(across),
    ]


def pour_approach(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Open gripper above the cup's handle (see :func:`_at_handle`); without a handle, as
    :func:`steps_pick.approach`."""
    if ctx.held is not None:
        approach(ctx, sub)
        return
    text = "TCP height over the {label}'s rim centre above its handle, before descending"
    rows = _at_handle(ctx, sub, "handle_hover_height", text)
    if not rows:
        approach(ctx, sub)
        return
    ctx.draft.add(sub.name, [*rows, gripper("open")])


def pour_descend(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Down around the cup's handle to the closing height, slowly (see :func:`_at_handle`)."""
    text = "TCP height over the {label}'s rim centre when closing on its handle"
    rows = _at_handle(ctx, sub, "handle_grasp_height", text) if ctx.held is None else []
    if not rows:
        descend(ctx, sub)
        return
    ctx.draft.add(sub.name, rows, speed=ctx.slow_speed())


def pour_carry(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Carry the cup over the target (as :func:`steps_pick.carry`), turning it about world z
    on the way so that the tilt axis (eef x, the handle–axis line) ends up where the
    ``pour_yaw_<target>`` placeholder says: the tilt then swings the gripper's approach axis
    in a well-conditioned plane of the arm (see :mod:`.rules_pour`)."""
    carry(ctx, sub)
    if ctx.held is None or sub.mentions("aside"):
        return
    target = ctx.target_of(sub)
    yaw = ctx.draft.param(
        f"pour_yaw_{slug(target)}",
        "angle",
        f"direction of the tilt axis (eef x, about world z from world x) over the {target}",
    )
    step = ctx.draft.steps[-1]
    turn_axis = AxisAlign(control="eef_x", reference="world_x", about="world_z", angle=yaw)
    ctx.draft.steps[-1] = step.model_copy(update={"controllers": [*step.controllers, turn_axis]})


def _over_target(ctx: SkillContext, sub: ReadSubtask):
    offset = ctx.draft.param(
        "pour_offset",
        "length",
        "the cup's rim centre relative to the target's rim centre while pouring (x, y, z)",
        "vector3",
    )
    rim = keypoint(ctx.held or ctx.object_of(sub), "rim_center")
    return align(rim, ctx.place_point(ctx.target_of(sub)), offset=offset)


def _tilt_step(ctx: SkillContext, sub: ReadSubtask, angles: str, text: str) -> None:
    """Tilt the held cup through the ``angles`` placeholder, its rim over the target."""
    d = ctx.draft
    tilts = d.param(angles, "angle", text, "scalar_list")
    duration = d.param("pour_duration", "time", "how long tilting the cup takes")
    d.add(sub.name, [_tilt(tilts), _over_target(ctx, sub)], duration=duration)


def pour_tilt(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Tip the held cup over the target, its mouth kept over the target's middle.

    The gripper pinches the handle across, so eef x runs from the handle toward the cup's
    axis: turning about it tips the cup sideways about its own diameter. The cup's rim
    centre (attached to the gripper since the grasp) is held over the target meanwhile;
    the executor moves the TCP around it through the lever arm.
    """
    _tilt_step(ctx, sub, "pour_angles", "tilt of the cup while pouring")


def _tilt(angles: str) -> AxisWaypoint:
    """The approach axis tilted from straight down about eef x through ``angles``."""
    return AxisWaypoint(control="eef_z", reference="-world_z", about="eef_x", angles=angles)


def pour_upright(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Turn the cup back upright over the target, as smoothly as it was tilted."""
    _tilt_step(ctx, sub, "upright_angles", "tilt from straight down to end at (0: upright)")
