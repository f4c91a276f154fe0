"""Step templates for contact tasks: pushing a drawer shut, pressing a button, erasing with
the eraser in hand (ironing, cutting and sweeping are in :mod:`.steps_tools`).

Contact is made and kept with ForceConstant: a step that moves into contact converges when
the measured push reaches the commanded force, so no surface height has to be known exactly.
"""

from __future__ import annotations

from common.contracts import controllers as ctl
from common.lib.perception.labels import mentioned_labels
from common.lib.perception.words import words_of
from services.agents.heuristic.context import SkillContext
from services.agents.heuristic.draft import (
    align,
    gripper,
    keypoint,
    pinch_along,
    point_along,
    point_down,
    push,
    spiral,
)
from services.agents.heuristic.subtasks import ReadSubtask


def contact_force(ctx: SkillContext) -> str:
    """The light push a step moving into contact converges on (a hard push would hit)."""
    return ctx.draft.param(
        "contact_force", "force", "light push that makes contact without an impact"
    )


def _normal(point: str) -> str:
    return f"surface_normal({point})"


def across(axis: str) -> str:
    """The horizontal direction perpendicular to ``axis``."""
    return f"crossprod(world_z,{axis})"


# --- close a drawer ---------------------------------------------------------------------------


def _drawer(ctx: SkillContext, sub: ReadSubtask) -> str:
    drawers = [o for o in sub.objects + ctx.labels if "drawer" in words_of(o)]
    return ctx.require(sub, "drawer", drawers)


BESIDE_HANDLE = ("beside_handle", "length", "sideways along the drawer face, clear of the handle")
PUSH_HEIGHT = ("push_height", "length", "TCP above the drawer front's centre while pushing")
"""Placeholders several drawer steps share: (name, quantity, description)."""


def _drawer_rows(ctx: SkillContext, sub: ReadSubtask) -> tuple[str, list]:
    """The drawer's front keypoint, and the TCP held in front of its face beside the handle."""
    front = keypoint(_drawer(ctx, sub), "front_center")
    d = ctx.draft
    standoff = d.param("standoff", "length", "TCP in front of the drawer face before pushing")
    beside = d.param(*BESIDE_HANDLE)
    normal = _normal(front)
    return front, [
        align("eef_tcp", front, normal, standoff),
        align("eef_tcp", front, across(normal), beside),
    ]


def _in_front(
    ctx: SkillContext, sub: ReadSubtask, height: tuple[str, str, str], *, height_first: bool
) -> list:
    """The TCP in front of the drawer face at the ``height`` placeholder above its centre,
    pointing down, the pinch across the face (the height row first or after the others)."""
    front, rows = _drawer_rows(ctx, sub)
    over = align("eef_tcp", front, "world_z", ctx.draft.param(*height))
    ordered = [over, *rows] if height_first else [*rows, over]
    return [*ordered, point_down(), pinch_along(_normal(front))]


def drawer_approach(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Closed gripper above and in front of the drawer face, beside its handle."""
    above = ("above_drawer", "length", "TCP above the drawer front's centre on the way in")
    rows = _in_front(ctx, sub, above, height_first=False)
    ctx.draft.add(sub.name, [*rows, gripper("close")])


def drawer_lower(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Down to pushing height in front of the drawer face."""
    ctx.draft.add(sub.name, _in_front(ctx, sub, PUSH_HEIGHT, height_first=True))


def drawer_push(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Push into the face until the drawer stops (shut): converges on the push force."""
    front = keypoint(_drawer(ctx, sub), "front_center")
    d = ctx.draft
    beside, height = d.param(*BESIDE_HANDLE), d.param(*PUSH_HEIGHT)
    force = d.param("push_force", "force", "force pushing the drawer shut")
    normal = _normal(front)
    d.add(
        sub.name,
        [
            push(f"-{normal}", force),
            align("eef_tcp", front, across(normal), beside),
            align("eef_tcp", front, "world_z", height),
            point_down(),
            pinch_along(normal),
        ],
    )


def drawer_back_off(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Away from the drawer face, out along its normal."""
    front = keypoint(_drawer(ctx, sub), "front_center")
    distance = ctx.draft.param("back_off", "length", "how far to move back from the drawer face")
    ctx.draft.add(sub.name, [align("eef_tcp", "eef_tcp", _normal(front), distance), point_down()])


# --- press a button ---------------------------------------------------------------------------


def is_button(label: str) -> bool:
    """True for labels that name a button or a switch."""
    return bool({"button", "switch"} & set(words_of(label)))


def _button(ctx: SkillContext, sub: ReadSubtask) -> str:
    buttons = [o for o in sub.objects + ctx.labels if is_button(o)]
    return keypoint(ctx.require(sub, "button", buttons), "front_center")


def _button_rows(front: str) -> list:
    normal = _normal(front)
    return [align("eef_tcp", front, across(normal), 0.0), align("eef_tcp", front, "world_z", 0.0)]


def _pointing_at_button(ctx: SkillContext, front: str) -> list:
    """The gripper pointing at the button face, pitched down by ``$button_pitch`` from its
    normal, the pinch horizontal along the face.

    Pitched down, the wrist and forearm lie above the line in front of the button (over
    what stands there) and the approach axis stays off the horizontal across the arm's
    plane, where it would be parallel to the first wrist joint (a singular wrist); the
    horizontal pinch keeps the palm's wide side parallel to the face. Three rows: the
    pitch (about the horizontal line along the face), the heading (about world z) and the
    roll (about the approach axis).
    """
    normal = _normal(front)
    pitch = ctx.draft.param(
        "button_pitch", "angle", "approach axis pitched down from the button's inward normal"
    )
    return [
        ctl.AxisAlign(
            control="eef_z",
            reference=f"-{normal}",
            about=f"crossprod({normal},world_z)",
            angle=pitch,
        ),
        ctl.AxisAlign(control="eef_z", reference=f"-{normal}", about="world_z", angle=0.0),
        ctl.AxisAlign(control="eef_y", reference=across(normal), about="eef_z", angle=0.0),
    ]


def _button_way(ctx: SkillContext, sub: ReadSubtask, name: str, text: str) -> list:
    """The TCP along the waypoints ``$<name>`` relative to the button's face, in the task
    frame of its normal (z out along the normal, y vertical), pointing at the button."""
    front = _button(ctx, sub)
    way = ctx.draft.param(name, "length", text, "vector3_list")
    return [
        ctl.PosWaypoint(control="eef_tcp", reference=front, axis=_normal(front), offsets=way),
        *_pointing_at_button(ctx, front),
    ]


def button_approach(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Closed gripper pointing at the button: first out along the pitched approach axis,
    high over whatever stands in front of the button (the hand turns there), then straight
    in to the standoff in front of the face."""
    text = (
        "TCP waypoints from the button face, task frame of its normal: where the hand turns, "
        "clear of what stands in front, then the standoff"
    )
    ctx.draft.add(sub.name, [*_button_way(ctx, sub, "button_way_in", text), gripper("close")])


def button_press(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Push the button in: converges when it bottoms out at the press force."""
    front = _button(ctx, sub)
    normal = _normal(front)
    force = ctx.draft.param("press_force", "force", "force pressing the button in")
    speed = ctx.slow_speed()
    ctx.draft.add(
        sub.name,
        [push(f"-{normal}", force), *_button_rows(front), *_pointing_at_button(ctx, front)],
        speed=speed,
    )


def button_back_off(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Back out along the button's normal to the standoff, then up the approach axis."""
    text = "TCP waypoints from the button face backing off: the standoff, then clear of it"
    ctx.draft.add(sub.name, _button_way(ctx, sub, "button_way_out", text))


# --- erase a scribble -------------------------------------------------------------------------


def _scribble(ctx: SkillContext, sub: ReadSubtask) -> str:
    """The scribble a subtask names, else the one the instruction names, else any."""
    said = [*sub.objects, *mentioned_labels(ctx.instruction, ctx.labels), *ctx.labels]
    marks = [o for o in said if o != ctx.tool and "scribble" in words_of(o)]
    return keypoint(ctx.require(sub, "scribble", marks), "surface_center")


def over(tool: str, target: str) -> list:
    """Two rows that keep ``tool`` straight above (or below) ``target`` (world x and y)."""
    return [align(tool, target, "world_x", 0.0), align(tool, target, "world_y", 0.0)]


def erase_approach(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Tool face above the scribble, square to the board."""
    tool, mark = ctx.tool_point(), _scribble(ctx, sub)
    normal = _normal(mark)
    hover = ctx.draft.param("hover_height", "length", "tool face above the surface before contact")
    ctx.draft.add(
        sub.name,
        [align(tool, mark, normal, hover), *over(tool, mark), point_along(f"-{normal}")],
    )


def erase_contact(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Onto the board over the scribble until pressing with the contact force."""
    tool, mark = ctx.tool_point(), _scribble(ctx, sub)
    normal = _normal(mark)
    force = contact_force(ctx)
    speed = ctx.slow_speed()
    ctx.draft.add(
        sub.name,
        [push(f"-{normal}", force), *over(tool, mark), point_along(f"-{normal}")],
        speed=speed,
    )


def erase_wipe(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Spiral over the scribble while pressing on the board (the paper's erasing step)."""
    tool, mark = ctx.tool_point(), _scribble(ctx, sub)
    normal = _normal(mark)
    d = ctx.draft
    force = d.param("press_force", "force", "force pressing the tool on the surface")
    radius = d.param("spiral_radius", "length", "outer radius of the wiping spiral")
    duration = d.param("wipe_duration", "time", "how long the wiping spiral takes")
    d.add(
        sub.name,
        [push(f"-{normal}", force), spiral(mark, normal, radius, tool), point_along(f"-{normal}")],
        duration=duration,
    )
