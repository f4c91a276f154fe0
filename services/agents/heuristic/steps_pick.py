"""Step templates for picking, carrying and placing (families place, pick_up, sort, fix_typo,
pour's grasp, unscrew's grasp).

Every template appends one step to the draft and declares its placeholders. Placeholder
names are ``<stem>`` or ``<stem>_<object>`` (object = label words joined by ``_``); the
Parameter Setter knows the stems (see the package README).
"""

from __future__ import annotations

from common.lib.perception.words import slug
from services.agents.heuristic.context import SkillContext, is_container
from services.agents.heuristic.draft import (
    align,
    gripper,
    keypoint,
    pinch_along,
    pinch_yaw,
    point_down,
)
from services.agents.heuristic.subtasks import ReadSubtask


def _pinch(ctx: SkillContext, label: str):
    """The pinch-orientation controller for grasping ``label``."""
    if ctx.handle_grasp and ctx.grasp_point(label).endswith("handle_center"):
        # across the handle: perpendicular to the line from the cup's axis to its handle
        rim, handle = keypoint(label, "rim_center"), keypoint(label, "handle_center")
        return pinch_along(f"crossprod(world_z,along({rim},{handle}))")
    name = f"grasp_yaw_{slug(label)}"
    return pinch_yaw(
        ctx.draft.param(
            name,
            "angle",
            f"direction of the pinch (about world z from world x) to grasp the {label}",
        )
    )


def _at_grasp_point(ctx: SkillContext, label: str, stem: str, text: str) -> list:
    """The TCP at the ``<stem>_<object>`` offset from the grasp point, pointing down, turned
    to pinch the object."""
    offset = ctx.draft.param(f"{stem}_{slug(label)}", "length", text, "vector3")
    return [
        align("eef_tcp", ctx.grasp_point(label), offset=offset),
        point_down(),
        _pinch(ctx, label),
    ]


def approach(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Open gripper above the object's grasp point, pointing down, turned to pinch it."""
    label = ctx.object_of(sub)
    text = f"TCP above the {label}'s grasp point before descending (x, y, z; base frame)"
    ctx.draft.add(
        sub.name, [*_at_grasp_point(ctx, label, "approach_offset", text), gripper("open")]
    )


def descend(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Down around the grasp point, slowly."""
    label = ctx.object_of(sub)
    text = f"TCP relative to the {label}'s grasp point when closing (x, y, z; base frame)"
    rows = _at_grasp_point(ctx, label, "grasp_offset", text)
    ctx.draft.add(sub.name, rows, speed=ctx.slow_speed())


def grasp(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Close the gripper; the object is held from now on."""
    ctx.held = ctx.object_of(sub)
    ctx.draft.add(sub.name, [gripper("close")])


def lift(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Straight up from where the gripper is (the pick_up family lifts higher)."""
    if ctx.held is None:
        retreat(ctx, sub)
        return
    if ctx.family == "pick_up":
        name, text = f"pickup_height_{slug(ctx.held)}", f"how high to lift the {ctx.held}"
    else:
        name, text = "lift_height", "how far to lift a grasped object straight up"
    height = ctx.draft.param(name, "length", text)
    ctx.draft.add(
        sub.name,
        [align("eef_tcp", "eef_tcp", "world_z", height), point_down()],
        speed=_carry_speed(ctx),
    )


def _carry_speed(ctx: SkillContext) -> str:
    return ctx.draft.param("carry_speed", "speed", "speed while carrying a grasped object")


def lift_over(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Raise the held object above the top of the obstacle."""
    obstacle = ctx.require(sub, "obstacle", [o for o in sub.objects if o != ctx.held])
    clearance = ctx.draft.param(
        "wall_clearance",
        "length",
        f"height of the held object's keypoint above the top of the {obstacle}",
    )
    ctx.draft.add(
        sub.name,
        [
            align(ctx.held_point(), keypoint(obstacle, "top_center"), "world_z", clearance),
            point_down(),
        ],
    )


def carry(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Move the held object to above its target (or aside / into a slot beside a reference)."""
    if ctx.held is None:
        approach(ctx, sub)
        return
    target = ctx.target_of(sub)
    held = slug(ctx.held)
    if sub.mentions("aside"):
        name = f"aside_offset_{held}"
        text = f"where to put the {ctx.held} out of the way, relative to the {target}"
    elif sub.mentions("slot") or sub.mentions("place") or sub.mentions("row"):
        name = f"slot_offset_{held}"
        text = f"the {ctx.held}'s place in the row relative to the {target}, while above it"
    else:
        name = f"place_offset_{held}"
        text = f"the {ctx.held}'s keypoint relative to the {target}'s while carried over it"
        if ctx.obstacle is not None:
            text += f" (high enough to clear the {ctx.obstacle})"
    offset = ctx.draft.param(name, "length", text, "vector3")
    controllers = [align(ctx.held_point(), ctx.place_point(target), offset=offset), point_down()]
    into = name.startswith("slot_offset") or (
        name.startswith("place_offset") and is_container(target)
    )
    if into and f"grasp_yaw_{held}" in ctx.draft.parameters:
        # several objects into one container may need one turned to fit beside the others;
        # into a row, the fingers must come down on the sides that face no neighbour (a
        # grasp by a handle keeps the pinch its handle sets)
        yaw = ctx.draft.param(
            f"place_yaw_{held}",
            "angle",
            f"direction of the pinch (about world z from world x) over the {target}",
        )
        controllers.append(pinch_yaw(yaw))
    ctx.draft.add(sub.name, controllers, speed=_carry_speed(ctx))


def lower(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Lower the held object into / onto its target, slowly (no object held: descend)."""
    if ctx.held is None:
        descend(ctx, sub)
        return
    target = ctx.target_of(sub)
    height = ctx.draft.param(
        f"release_height_{slug(ctx.held)}",
        "length",
        f"height of the {ctx.held}'s keypoint above the {target}'s when letting go",
    )
    speed = ctx.slow_speed()
    ctx.draft.add(
        sub.name,
        [align(ctx.held_point(), ctx.place_point(target), "world_z", height), point_down()],
        speed=speed,
    )
    ctx.set_down = True


def release(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Open the gripper; nothing is held afterwards. An object set down is let go of with the
    fingers opened just off it, not all the way: fully open, they reach into what was put
    beside it."""
    by = None
    if ctx.held is not None and ctx.set_down:
        by = ctx.draft.param(
            "release_opening", "length", "how much further apart the fingers open to let go"
        )
    ctx.held, ctx.set_down = None, False
    ctx.draft.add(sub.name, [gripper("open", by=by)])


def retreat(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Straight up, away from everything (with a tool: the tool's face moves)."""
    height = ctx.draft.param("retreat_height", "length", "how far to move straight up when done")
    control = ctx.tool_point() if ctx.tool is not None else "eef_tcp"
    ctx.draft.add(sub.name, [align(control, control, "world_z", height), point_down()])


PICK_STEPS = {
    "approach": approach,
    "descend": descend,
    "grasp": grasp,
    "lift": lift,
    "lift_over": lift_over,
    "carry": carry,
    "lower": lower,
    "release": release,
    "retreat": retreat,
}
"""Action → template, shared by every family that picks things up."""
