"""Step templates for the tools in hand: ironing, cutting and sweeping (and lifting a tool).

The tool's working face (its keypoint, see :meth:`.context.SkillContext.tool_point`) is the
controlled point; contact is made with a light ForceConstant (:func:`.steps_contact.
contact_force`) or, where a surface edge could catch the tool, held by position just above
the surface.
"""

from __future__ import annotations

from common.contracts.controllers import AxisAlign
from common.lib.perception.labels import mentioned_labels
from common.lib.perception.words import slug, words_of
from services.agents.heuristic.context import SkillContext
from services.agents.heuristic.draft import align, keypoint, pinch_along, point_down, push
from services.agents.heuristic.steps_contact import across, contact_force, over
from services.agents.heuristic.subtasks import ReadSubtask

# --- iron along a strip -----------------------------------------------------------------------


def _strip_ends(ctx: SkillContext, sub: ReadSubtask) -> tuple[str, str]:
    strips = [o for o in sub.objects if o != ctx.tool] or [
        o for o in ctx.labels if o not in ("table", "robot", ctx.tool)
    ]
    strip = ctx.require(sub, "cloth", strips)
    return keypoint(strip, "left_end"), keypoint(strip, "right_end")


def _along_stroke(start: str, end: str) -> AxisAlign:
    """The tool's long axis (eef x) along the stroke, like a hand-held iron."""
    return AxisAlign(control="eef_x", reference=f"along({start},{end})", about="world_z")


def iron_approach(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Iron above the cloth's left end (as the camera sees it), turned along the cloth."""
    start, end = _strip_ends(ctx, sub)
    offset = ctx.draft.param(
        "approach_offset_iron", "length", "tool face above the start of the stroke", "vector3"
    )
    ctx.draft.add(
        sub.name,
        [align(ctx.tool_point(), start, offset=offset), point_down(), _along_stroke(start, end)],
    )


def iron_contact(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Down onto the cloth's left end until pressing with the ironing force."""
    start, end = _strip_ends(ctx, sub)
    force = contact_force(ctx)
    speed = ctx.slow_speed()
    ctx.draft.add(
        sub.name,
        [
            push("-world_z", force),
            *over(ctx.tool_point(), start),
            point_down(),
            _along_stroke(start, end),
        ],
        speed=speed,
    )


def iron_stroke(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Slide to the other end along the cloth while pressing."""
    start, end = _strip_ends(ctx, sub)
    line = f"along({start},{end})"
    tool = ctx.tool_point()
    d = ctx.draft
    force = d.param("iron_force", "force", "force pressing the iron on the cloth")
    speed = d.param("iron_speed", "speed", "speed of the ironing stroke")
    d.add(
        sub.name,
        [
            push("-world_z", force),
            align(tool, end, line, 0.0),
            align(tool, end, across(line), 0.0),
            point_down(),
            _along_stroke(start, end),
        ],
        speed=speed,
    )


# --- cut --------------------------------------------------------------------------------------


def _cut_target(ctx: SkillContext, sub: ReadSubtask) -> str:
    def cuttable(label: str) -> bool:
        return label != ctx.tool and "board" not in words_of(label)

    items = [o for o in sub.objects if cuttable(o)]
    items = items or [o for o in mentioned_labels(ctx.instruction, ctx.labels) if cuttable(o)]
    return ctx.require(sub, "object to cut", items)


def _blade(tool: str, target: str) -> AxisAlign:
    """The blade's edge turned across the target (from its right end to its left end)."""
    across = f"along({keypoint(target, 'right_end')},{keypoint(target, 'left_end')})"
    return AxisAlign(control=f"edge_tangent({tool})", reference=across, about="world_z")


def cut_approach(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Blade above the object's top, turned across its width."""
    target = _cut_target(ctx, sub)
    offset = ctx.draft.param(
        f"approach_offset_{slug(target)}",
        "length",
        "blade edge above the top before cutting",
        "vector3",
    )
    tool = ctx.tool_point()
    ctx.draft.add(
        sub.name,
        [
            align(tool, keypoint(target, "top_center"), offset=offset),
            point_down(),
            _blade(tool, target),
        ],
    )


def cut_through(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Push the blade down through the object until the board under it stops the blade (a
    push that converges on that contact): how far down the edge goes does not rest on where
    the view puts the held blade's edge, which a thin edge leaves uncertain by a centimetre."""
    target = _cut_target(ctx, sub)
    tool, top = ctx.tool_point(), keypoint(target, "top_center")
    force = ctx.draft.param(
        "cut_force", "force", f"push through the {target} that the board under it stops"
    )
    speed = ctx.draft.param("cut_speed", "speed", "speed of the blade through the object")
    ctx.draft.add(
        sub.name,
        [push("-world_z", force), *over(tool, top), point_down(), _blade(tool, target)],
        speed=speed,
    )


# --- sweep ------------------------------------------------------------------------------------


def _pan(ctx: SkillContext, sub: ReadSubtask) -> str:
    pans = [o for o in ctx.labels if "dustpan" in words_of(o) or "pan" in words_of(o)]
    return ctx.require(sub, "dustpan", pans)


def _sweep_objects(ctx: SkillContext, sub: ReadSubtask) -> tuple[str, str]:
    pan = _pan(ctx, sub)
    pieces = [o for o in sub.objects if o not in (ctx.tool, pan)]
    piece = ctx.require(sub, "piece to sweep", pieces)
    return keypoint(piece, "body_center"), keypoint(pan, "inside_center")


def _sweep_frame(piece: str, inside: str) -> tuple[str, str]:
    away = f"along({inside},{piece})"
    return away, across(away)


def _stroke_frame(ctx: SkillContext, sub: ReadSubtask, piece: str) -> tuple[str, str, object]:
    """A stroke from behind the piece toward the dustpan's lip: the axis away from the lip
    through the piece, the axis across it, and the brush square to that line (its face pushes
    the piece straight ahead instead of letting it slide off the brush's end)."""
    away = f"along({keypoint(_pan(ctx, sub), 'lip_center')},{piece})"
    return away, across(away), pinch_along(away)


def _square_to_pan(ctx: SkillContext, sub: ReadSubtask) -> object:
    """The brush's length along the dustpan's lip (pinch along the dustpan's axis), so that it
    enters the dustpan square even when the piece comes in at an angle."""
    pan = _pan(ctx, sub)
    return pinch_along(f"along({keypoint(pan, 'inside_center')},{keypoint(pan, 'lip_center')})")


def _stroke_square(ctx: SkillContext, sub: ReadSubtask, piece: str) -> object:
    """The brush square to its stroke: the pinch along the line from the lip through the
    piece, turned about world z by ``stroke_turn_<piece>`` (0 unless the brush comes down
    around the piece, off that line: then square to its own straight way to the lip)."""
    away = _stroke_frame(ctx, sub, piece)[0]
    turn = ctx.draft.param(
        f"stroke_turn_{slug(piece.removesuffix('_body_center'))}",
        "angle",
        "the brush's turn about world z from square to the line from the lip through the piece",
    )
    return AxisAlign(control="eef_y", reference=away, about="world_z", angle=turn)


def _behind_piece(ctx: SkillContext, sub: ReadSubtask, piece: str) -> tuple[list, object]:
    """The brush behind the piece on the line of its stroke, and square to that stroke."""
    away, sideways, _ = _stroke_frame(ctx, sub, piece)
    tool = ctx.tool_point()
    name = slug(piece.removesuffix("_body_center"))
    behind = ctx.draft.param(
        f"behind_{name}", "length", "brush behind the piece, on the far side from the dustpan"
    )
    aside = ctx.draft.param(
        f"stroke_aside_{name}",
        "length",
        "brush beside the line from the lip through the piece (0: on it)",
    )
    square = _stroke_square(ctx, sub, piece)
    return [align(tool, piece, away, behind), align(tool, piece, sideways, aside)], square


def _lip_frame(ctx: SkillContext, sub: ReadSubtask) -> tuple[str, str, str]:
    """The dustpan's lip keypoint, its axis out of the lip and the axis across it."""
    pan = _pan(ctx, sub)
    lip = keypoint(pan, "lip_center")
    out = f"along({keypoint(pan, 'inside_center')},{lip})"
    return lip, out, across(out)


def _at_lip(ctx: SkillContext, sub: ReadSubtask) -> tuple[list, object] | None:
    """Where a finishing stroke (one that names no piece) puts the brush in front of the lip,
    and the brush's turn: outside a corner of the lip, its length along the dustpan's axis
    (a subtask naming a corner), or on the axis before the lip, square to it. None for a
    subtask that names a piece."""
    pan = _pan(ctx, sub)
    if any(o not in (ctx.tool, pan) for o in sub.objects):
        return None
    lip, out, side = _lip_frame(ctx, sub)
    tool, d = ctx.tool_point(), ctx.draft
    if sub.mentions("corner"):
        start = d.param(
            f"gather_start_{_corner_word(sub)}",
            "length",
            "brush outside the lip's corner, from the dustpan's axis, at the gathering's start",
        )
        spot = [
            align(tool, lip, out, d.param("gather_out", "length", _GATHER_OUT)),
            align(tool, lip, _corner_side(sub, side), start),
        ]
        return spot, pinch_along(side)
    start = d.param(
        "gather_push_start", "length", "brush before the lip where the last push in starts"
    )
    return [align(tool, lip, out, start), align(tool, lip, side, 0.0)], pinch_along(out)


def _corner_word(sub: ReadSubtask) -> str:
    """The corner a finishing stroke names: ``right`` or ``left`` (seen facing the opening)."""
    return "right" if sub.mentions("right") else "left"


def _corner_side(sub: ReadSubtask, side: str) -> str:
    """The axis across the dustpan toward the corner the subtask names: the right one (seen
    facing the dustpan's opening) lies along world z × the axis out of the lip."""
    return side if sub.mentions("right") else f"-{side}"


_GATHER_OUT = "brush's middle in front of the dustpan's lip while gathering along it"


def sweep_gather(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Sweep along the front of the dustpan's lip from outside a corner to near its axis,
    the brush's length along the axis, its face just over the dustpan's floor height: what a
    slanting stroke pushed aside to the corner comes in front of the lip's middle."""
    lip, out, side = _lip_frame(ctx, sub)
    tool, d = ctx.tool_point(), ctx.draft
    end = d.param("gather_end", "length", "brush beside the dustpan's axis where gathering ends")
    speed = d.param("sweep_speed", "speed", "speed of the sweeping stroke")
    inside = keypoint(_pan(ctx, sub), "inside_center")
    d.add(
        sub.name,
        [
            _sweep_height(ctx, inside),  # by position: over the edge of the ramp's side
            align(tool, lip, out, d.param("gather_out", "length", _GATHER_OUT)),
            align(tool, lip, _corner_side(sub, side), end),
            point_down(),
            pinch_along(side),
        ],
        speed=speed,
    )


def sweep_approach(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Brush above the table behind the piece (on its far side from the dustpan), or where
    a finishing stroke starts (:func:`_at_lip`)."""
    finishing = _at_lip(ctx, sub)
    if finishing is not None:
        spot, turn = finishing
        tool, lip = ctx.tool_point(), _lip_frame(ctx, sub)[0]
        if sub.mentions("corner"):
            hover = ctx.draft.param(
                f"gather_hover_{_corner_word(sub)}",
                "length",
                "brush face over the lip on arrival: over anything tall on the way there",
            )
        else:
            hover = ctx.draft.param("hover_height", "length", "brush face over the table")
        ctx.draft.add(sub.name, [*spot, align(tool, lip, "world_z", hover), point_down(), turn])
        return
    piece, _ = _sweep_objects(ctx, sub)
    behind, square = _behind_piece(ctx, sub, piece)
    tool, d = ctx.tool_point(), ctx.draft
    hover = d.param(
        f"sweep_hover_{slug(piece.removesuffix('_body_center'))}",
        "length",
        "brush face above the piece on arrival: over anything tall on the way there",
    )
    d.add(
        sub.name,
        [*behind, align(tool, piece, "world_z", hover), point_down(), square],
    )


def _sweep_height(ctx: SkillContext, inside: str) -> object:
    height = ctx.draft.param(
        "sweep_height",
        "length",
        "brush face above the dustpan's floor while pushing in (clears its lip and ramp)",
    )
    return align(ctx.tool_point(), inside, "world_z", height)


def _sweep_press(ctx: SkillContext) -> object:
    """The bristles kept on the surface by a light push down (world z out of motion control):
    the held brush's bristle tip is measured from its segment to within a centimetre or two,
    too coarse for a position a few millimetres over the table. Up to the dustpan's lip only:
    pushed along the table into the ramp the bristles jam at its start, so the push in is
    held by position over the dustpan's floor (:func:`_sweep_height`)."""
    force = ctx.draft.param(
        "sweep_force", "force", "light push keeping the bristles on the table while sweeping"
    )
    return push("-world_z", force)


def sweep_lower(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Brush down behind the piece, or where a finishing stroke starts (:func:`_at_lip`),
    until the bristles touch the table (a light push that converges on contact)."""
    speed = ctx.slow_speed()
    finishing = _at_lip(ctx, sub)
    if finishing is not None:
        spot, turn = finishing
        ctx.draft.add(
            sub.name, [push("-world_z", contact_force(ctx)), *spot, point_down(), turn], speed=speed
        )
        return
    piece, _ = _sweep_objects(ctx, sub)
    behind, square = _behind_piece(ctx, sub, piece)
    ctx.draft.add(
        sub.name,
        [push("-world_z", contact_force(ctx)), *behind, point_down(), square],
        speed=speed,
    )


def sweep_stroke(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Push the piece along the table toward the dustpan, the bristles on the surface:
    up to the dustpan's lip, on its axis, when the subtask says so (the piece then enters
    straight in the next step), else straight into the dustpan."""
    piece, inside = _sweep_objects(ctx, sub)
    tool, d = ctx.tool_point(), ctx.draft
    speed = d.param("sweep_speed", "speed", "speed of the sweeping stroke")
    if sub.mentions("lip"):
        # the stroke ends on the dustpan's axis, so that the push in enters centred
        lip, out, side = _lip_frame(ctx, sub)
        end = d.param("lip_stop", "length", "where the brush stops before the dustpan's lip")
        goal = [align(tool, lip, out, end), align(tool, lip, side, 0.0)]
        square = _stroke_square(ctx, sub, piece)
        hold = _sweep_press(ctx)  # on the table all the way: no edge before the lip
    else:
        away, sideways = _sweep_frame(piece, inside)
        end = d.param(
            "sweep_end", "length", "where the brush stops, from the dustpan's inside centre"
        )
        goal = [align(tool, inside, away, end), align(tool, inside, sideways, 0.0)]
        square = _square_to_pan(ctx, sub)
        hold = _sweep_height(ctx, inside)  # into the dustpan: over its ramp and lip
    d.add(sub.name, [hold, *goal, point_down(), square], speed=speed)


def sweep_push_in(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Push straight into the dustpan along its axis (lip to inside), brush square to it."""
    inside = keypoint(_pan(ctx, sub), "inside_center")
    _, axis, side = _lip_frame(ctx, sub)
    tool, d = ctx.tool_point(), ctx.draft
    end = d.param("sweep_end", "length", "where the brush stops, from the dustpan's inside centre")
    speed = d.param("sweep_speed", "speed", "speed of the sweeping stroke")
    d.add(
        sub.name,
        [
            _sweep_height(ctx, inside),
            align(tool, inside, axis, end),
            align(tool, inside, side, 0.0),
            point_down(),
            pinch_along(axis),
        ],
        speed=speed,
    )


def tool_lift(ctx: SkillContext, sub: ReadSubtask) -> None:
    """Tool face straight up off the surface."""
    tool = ctx.tool_point()
    height = ctx.draft.param("retreat_height", "length", "how far to move straight up when done")
    ctx.draft.add(sub.name, [align(tool, tool, "world_z", height), point_down()])
