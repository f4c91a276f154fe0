"""Parameter rules for picking, carrying and placing, from the measured objects.

The gripper's geometry sets the margins: the fingertips reach :data:`FINGER_BELOW_TCP` below
the TCP and the palm starts :data:`PALM_ABOVE_TCP` above it, so a grasp keeps the fingertips
off the support and the palm above the object's top. Every rule returns
``(value, unit, rationale)`` with SI values in base-frame metres, radians, newtons, seconds.
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np

from common.lib.perception.extents import ObjectExtents
from common.lib.perception.words import slug
from services.agents.heuristic.context import is_obstacle
from services.agents.heuristic.measure import PALM_HALF_M, pinch_angle
from services.agents.heuristic.packing import Item, centre_row, strip_layout
from services.agents.heuristic.reach import reachable_from_above
from services.agents.heuristic.rules_contact import (
    HAND_HALF_WIDTH_M,
    POUR_CLEARANCE,
    button_view_of,
)
from services.agents.heuristic.scene_facts import Rule, RuleFn, SceneFacts, fixed, gentle
from services.agents.heuristic.typo import find_typo

FINGER_BELOW_TCP = 0.015
"""The fingertips reach this far below the TCP (m)."""
PALM_ABOVE_TCP = 0.035
"""The palm starts this far above the TCP (m)."""
MARGIN = 0.004
"""Extra clearance on the gripper geometry (m)."""
CLEARANCE = 0.04
"""A carried object's bottom passes this far above what it crosses (m)."""
HOVER = 0.06
"""The fingertips wait this far above an object's top before descending (m)."""
ROUND_RATIO = 0.92
"""A footprint whose narrow/wide ratio exceeds this is round: the pinch need not turn."""
SPREAD_M = 0.03
"""Objects put into one container are spread this far apart from its centre (m)."""


def _object(facts: SceneFacts, name: str) -> str | None:
    return facts.object_in(name)


def _vector(z: float, x: float = 0.0, y: float = 0.0) -> list[float]:
    return [round(x, 4), round(y, 4), round(z, 4)]


HANDLE_PALM_MARGIN = 0.015
"""A handle stands beside a wide top (a cup's rim) that the palm passes over: more room."""


def grasp_tcp_z(facts: SceneFacts, label: str, handle: bool = False) -> float | None:
    """Where the TCP closes on ``label`` (m): mid height, fingertips off the support, palm
    above the top."""
    size = facts.size(label)
    if size is None:
        return None
    palm = HANDLE_PALM_MARGIN if handle else MARGIN
    return max(
        size.mid_z,
        size.support_z + FINGER_BELOW_TCP + MARGIN,
        size.top_z - PALM_ABOVE_TCP + palm,
    )


def approach_offset(facts: SceneFacts, name: str) -> Rule:
    """TCP above the grasp point: fingertips :data:`HOVER` above the object's top."""
    label = _object(facts, name)
    control = facts.control_of(name)
    if label is None or (control is not None and control != "eef_tcp"):
        return _vector(0.05), "m", "tool face 5 cm above the start point"
    size = facts.size(label)
    reference = facts.reference_of(name)
    kp_z = facts.keypoint_z(reference) if reference else None
    if size is None or kp_z is None:
        return _vector(0.12), "m", f"the {label} is hard to measure: hover 12 cm above it"
    z = size.top_z + FINGER_BELOW_TCP + HOVER - kp_z
    shift, why = grasp_shift(facts, label, "handle" in (reference or ""))
    return _vector(z, *shift), "m", f"fingertips {HOVER * 100:.0f} cm above the {label}'s top{why}"


SHIFT_STEP_M = 0.005
PAD_END_MARGIN_M = 0.02
"""A shifted grasp keeps the pads' centres this far inside the object's end (m): the pad's half
width and a margin."""


def _palm_overlap(facts: SceneFacts, label: str, xy: np.ndarray, yaw: float, tcp_z: float) -> float:
    """How far anything else under the palm rises above the palm's bottom when the TCP
    closes at ``xy``, ``tcp_z`` with the pinch along ``yaw`` (m; ≤ 0: clear)."""
    top = facts.measure.obstacle_height(label, xy, yaw, (0.0,), half_m=PALM_HALF_M)
    return top - (tcp_z + PALM_ABOVE_TCP) if top > 0 else -1.0


def grasp_shift(facts: SceneFacts, label: str, handle: bool = False) -> tuple[np.ndarray, str]:
    """Where along an elongated object to close (xy offset from its grasp point, m; and
    why): its middle, unless the palm or the open fingers coming down there would meet
    something standing beside it — then the nearest point along its length, pads still on
    it, where both are clear."""
    zero = np.zeros(2)
    size, tcp_z = facts.size(label), grasp_tcp_z(facts, label, handle)
    if size is None or tcp_z is None or size.length_m <= 0:
        return zero, ""
    yaw = float(grasp_yaw(facts, f"grasp_yaw_{slug(label)}")[0])
    centre = size.center[:2]
    offsets = (-OPEN_PAD_OFFSET_M, OPEN_PAD_OFFSET_M)

    def clear(xy: np.ndarray) -> bool:
        fingers = facts.measure.obstacle_height(label, xy, yaw, offsets)
        return (
            fingers <= tcp_z - FINGER_BELOW_TCP and _palm_overlap(facts, label, xy, yaw, tcp_z) <= 0
        )

    if clear(centre):
        return zero, ""
    along = np.array([-np.sin(yaw), np.cos(yaw)])  # across the pinch: the object's length
    reach = size.length_m / 2 - PAD_END_MARGIN_M
    steps = int(reach // SHIFT_STEP_M)
    for k in range(1, steps + 1):
        for sign in (1.0, -1.0):
            shift = sign * k * SHIFT_STEP_M * along
            if clear(centre + shift):
                return (
                    shift,
                    f"; {k * SHIFT_STEP_M * 100:.1f} cm along it, clear of what stands beside it",
                )
    return zero, ""


def grasp_offset(facts: SceneFacts, name: str) -> Rule:
    """TCP relative to the grasp point when closing (see :func:`grasp_tcp_z`)."""
    label = _object(facts, name)
    reference = facts.reference_of(name)
    if label is None or reference is None:
        return _vector(0.0), "m", "close at the grasp point"
    handle = "handle" in reference
    tcp_z, kp_z = grasp_tcp_z(facts, label, handle), facts.keypoint_z(reference)
    if tcp_z is None or kp_z is None:
        return _vector(0.0), "m", f"the {label} is hard to measure: close at its keypoint"
    shift, why = grasp_shift(facts, label, handle)
    return (
        _vector(tcp_z - kp_z, *shift),
        "m",
        f"TCP {tcp_z * 100:.1f} cm high: fingertips clear of what the {label} stands on, "
        f"palm above its top{why}",
    )


OPEN_PAD_OFFSET_M = 0.0475
"""Open fingers: each pad's centre lies this far from the TCP along the pinch (m)."""
MAX_PINCH_WIDTH_M = 0.07
"""Widest footprint the open gripper closes on with room to spare (m)."""
SIDE_TURNS_RAD = tuple(np.radians(d) for d in (-30.0, -15.0, 15.0, 30.0))
"""Pinches turned off an object's sides tried when the pads would come down on something
beside it (a neighbouring block in a row): the pads close on two edges and turn it square."""


def grasp_yaw(facts: SceneFacts, name: str) -> Rule:
    """Pinch across the object's narrowest width — of the pinches that fit, the one whose
    open fingers come down on free table (nothing else under the pads); round objects keep
    the pinch as it is unless something is in the way."""
    label = _object(facts, name)
    current = facts.measure.pinch_yaw
    size = facts.size(label) if label else None
    if size is None or size.length_m <= 0:
        return round(current, 4), "rad", "keep the pinch as it is"
    round_footprint = size.width_m / size.length_m > ROUND_RATIO
    base = current if round_footprint else size.width_yaw
    options = [base + k * np.pi / 4 for k in range(4)] if round_footprint else [base]
    if not round_footprint:
        across = facts.measure.width_along(label, base + np.pi / 2)
        if across <= MAX_PINCH_WIDTH_M:
            options.append(base + np.pi / 2)
    sides = list(options)
    if not round_footprint:
        # turned off the sides, the pads close on two edges and square the object up
        options += [
            yaw + turn
            for yaw in sides
            for turn in SIDE_TURNS_RAD
            if facts.measure.width_along(label, yaw + turn) <= MAX_PINCH_WIDTH_M
        ]
    centre = size.center[:2]
    offsets = (-OPEN_PAD_OFFSET_M, OPEN_PAD_OFFSET_M)
    places = [(centre, ()), *_known_placement(facts, label)]

    tcp_z = grasp_tcp_z(facts, label)

    def blocked(yaw: float) -> float:
        """The highest obstacle under the open fingers where they pick and where they place
        (the pinch keeps its yaw while carried), and under the palm where it comes down
        closing on the object, if it reaches the palm (the palm is wide along the pinch: a
        drawer opened beside a cube was struck by it)."""
        fingers = max(
            facts.measure.obstacle_height(label, xy, yaw, offsets, ignore) for xy, ignore in places
        )
        overlap = -1.0 if tcp_z is None else _palm_overlap(facts, label, centre, yaw, tcp_z)
        if overlap <= 0 or tcp_z is None:
            return fingers
        return max(fingers, tcp_z + PALM_ABOVE_TCP + overlap)  # the top under the palm

    def turn(yaw: float) -> float:
        return abs(pinch_angle(yaw, current) - current)

    def off_side(yaw: float) -> float:
        return min(abs(pinch_angle(yaw, side) - side) for side in sides)

    best = min(options, key=lambda yaw: (round(blocked(yaw), 2), off_side(yaw), turn(yaw)))
    angle = pinch_angle(best, current)
    why = (
        "round: keep the pinch"
        if round_footprint and best == base
        else (f"pinch across the {label} ({facts.measure.width_along(label, best) * 100:.1f} cm)")
    )
    if blocked(best) > 0.005:
        why += f"; something {blocked(best) * 100:.0f} cm tall is near the fingers"
    return round(angle, 4), "rad", why


def _known_placement(facts: SceneFacts, label: str) -> list[tuple[np.ndarray, tuple[str, ...]]]:
    """Where ``label`` will be put down, when the scene already tells (the spare letter block
    goes where the wrong one stands; that block is gone by then): [(xy, labels to ignore)]."""
    if facts.family != "fix_typo":
        return []
    typo = find_typo(facts.measure)
    if label != typo.spare:
        return []
    return [(facts.measure.size(typo.wrong).center[:2], (typo.wrong,))]


MIN_LIFT = 0.12
"""A grasped object is lifted at least this far (m)."""


def lift_height(facts: SceneFacts, name: str) -> Rule:
    """Up until the held object's bottom clears the tallest other object by CLEARANCE."""
    held = None
    for usage in facts.usages(name):
        held = held or facts.held_at(usage.step_index)
    size = facts.size(held) if held else None
    if size is None:
        return MIN_LIFT, "m", f"{MIN_LIFT * 100:.0f} cm up"
    others = [
        facts.size(label)
        for label in facts.measure.labels
        if label not in ("table", "robot", held, facts.tool)
    ]
    tallest = max((o.top_z for o in others if o is not None), default=0.0)
    lift = max(MIN_LIFT, tallest + CLEARANCE - size.underside_z)
    return round(lift, 4), "m", f"its bottom {CLEARANCE * 100:.0f} cm above the tallest object"


def _held_below_keypoint(facts: SceneFacts, label: str, keypoint: str | None) -> float:
    """How far the held object (and the fingertips) reach below its keypoint (m)."""
    size = facts.size(label)
    kp_z = facts.keypoint_z(keypoint) if keypoint else None
    if size is None or kp_z is None:
        return 0.05
    fingertips = FINGER_BELOW_TCP
    tcp_z = grasp_tcp_z(facts, label)
    if tcp_z is not None:
        fingertips = kp_z - (tcp_z - FINGER_BELOW_TCP)
    return max(kp_z - size.underside_z, fingertips, 0.0)


def wall_clearance(facts: SceneFacts, name: str) -> Rule:
    """Held object's keypoint above the wall's top: its lowest point clears by CLEARANCE."""
    held, control = _carried(facts, name)
    below = _held_below_keypoint(facts, held, control) if held else 0.05
    return round(below + CLEARANCE + 0.01, 4), "m", "the ball and fingertips pass 5 cm over it"


def _carried(facts: SceneFacts, name: str) -> tuple[str | None, str | None]:
    control = facts.control_of(name)
    held = facts.object_in(control) if control and control != "eef_tcp" else None
    return held, control


def place_offset(facts: SceneFacts, name: str) -> Rule:
    """Carry height over the target (and what was put into it before); several objects
    into one target are spread apart (:func:`_spread`)."""
    held, control = _carried(facts, name)
    reference = facts.reference_of(name)
    target = facts.object_in(reference) if reference else None
    below = _held_below_keypoint(facts, held, control) if held else 0.05
    ref_z = facts.keypoint_z(reference) if reference else None
    target_size = facts.size(target) if target else None
    top = _filled_top(facts, name, target) if target_size else (ref_z or 0.0)
    z = top - (ref_z if ref_z is not None else top) + below + CLEARANCE
    why = f"its bottom {CLEARANCE * 100:.0f} cm above the {target}'s top"
    if target_size is not None and top > target_size.top_z:
        why += " and what was put into it before"
    obstacle = next((o for o in facts.measure.labels if is_obstacle(o)), None)
    obstacle_size = facts.size(obstacle) if obstacle else None
    if obstacle_size is not None and ref_z is not None:
        over = obstacle_size.top_z - ref_z + below + CLEARANCE + 0.01
        if over > z:
            z, why = over, f"high enough to pass over the {obstacle}"
    if facts.family == "pour":
        z, why = max(z, POUR_CLEARANCE), "as high as it will be held while pouring"
    x, y = _spread(facts, name, target)
    return _vector(z, x, y), "m", why


def _sharing(facts: SceneFacts, name: str, target: str | None) -> list[str]:
    """The ``place_offset`` placeholders of every object put into ``target``, in order."""
    names = facts.targets_of("place_offset").get(target or "", [name])
    return names if name in names else [name]


def _filled_top(facts: SceneFacts, name: str, target: str) -> float:
    """The top of ``target`` (m) once the objects put into it before ``name`` stand in it:
    the container's own top, or an earlier object standing on its floor, if taller."""
    names = _sharing(facts, name, target)
    box = facts.size(target)
    assert box is not None
    tops = [box.top_z]
    for earlier in names[: names.index(name)]:
        held = facts.object_in(earlier)
        size = facts.size(held) if held else None
        if size is not None:
            tops.append(box.underside_z + size.top_z - size.underside_z)
    return max(tops)


ELONGATED = 0.6
"""A footprint narrower than this fraction of its length is a bar (a banana, a marker)."""
SPREAD_MARGIN_M = 0.015
WALL_MARGIN_M = 0.02
"""Objects put into a container come down with their centre this far plus their own half
size in from its footprint's side (a wall's thickness and the footprint's depth noise)."""
"""Objects put into one container come down at least this far apart (m)."""


def _bar(facts: SceneFacts, names: list[str]) -> str | None:
    """The most elongated of the objects of ``names`` (None when none is a bar)."""
    bars = []
    for placeholder in names:
        held = facts.object_in(placeholder)
        size = facts.size(held) if held else None
        if held is not None and size is not None and size.roundness < ELONGATED:
            bars.append((size.roundness, held))
    return min(bars)[1] if bars else None


def _radius(facts: SceneFacts, placeholder: str, bar: str | None) -> float:
    """How far the object of ``placeholder`` reaches from its centre along the spread (m):
    half the bar's width across it, half the footprint's widest width for the others
    (they may come turned any way)."""
    held = facts.object_in(placeholder)
    size = facts.size(held) if held else None
    if size is None:
        return SPREAD_M / 2
    return (size.width_m if held == bar else size.length_m) / 2


def _spread(facts: SceneFacts, name: str, target: str | None) -> tuple[float, float]:
    """(x, y) offset from the target's keypoint of ``name``'s object (:func:`_layout`)."""
    offset, _ = _layout(facts, name, target)
    return offset


def _item(facts: SceneFacts, placeholder: str) -> Item:
    held = facts.object_in(placeholder)
    size = facts.size(held) if held else None
    if size is None:
        return Item(SPREAD_M / 2, SPREAD_M / 2, bar=False)
    return Item(size.width_m / 2, size.length_m / 2, bar=size.roundness < ELONGATED)


def _layout(
    facts: SceneFacts, name: str, target: str | None
) -> tuple[tuple[float, float], float | None]:
    """Where ``name``'s object comes down among those put into one target — its (x, y)
    offset from the target's keypoint — and the pinch yaw (rad) it must be turned to there
    (None: as it was grasped).

    A row centred on the target, along which neighbours stand at least :data:`SPREAD_M` · 2
    apart and clear of each other by :data:`SPREAD_MARGIN_M`. The row runs across the most
    elongated of them as it is carried (the pinch direction of its grasp: a parallel gripper
    holds a bar across it), so that the others come down beside it, not on it; along the
    container's longest side when none is a bar. In a round container the row slides to
    where the worst placed of them has the most room (:func:`packing.centre_row`). When more
    than two do not fit one row in a box, bars are turned to lie along its long side in
    strips beside columns of the others (:func:`packing.strip_layout`), or else spread over a
    grid (:func:`_grid_slot`)."""
    names = _sharing(facts, name, target)
    if len(names) < 2:
        return (0.0, 0.0), None
    index = names.index(name)
    bar = _bar(facts, names)
    radii = [_radius(facts, n, bar) for n in names]
    row = np.cumsum(
        [0.0] + [max(2 * SPREAD_M, a + b + SPREAD_MARGIN_M) for a, b in itertools.pairwise(radii)]
    )
    positions = row - row[-1] / 2
    box = facts.size(target) if target else None
    if bar:
        yaw = float(grasp_yaw(facts, f"grasp_yaw_{slug(bar)}")[0])  # type: ignore[arg-type]
    elif box is not None:  # along the container's longest side
        axis = box.footprint.axes[int(np.argmax(box.footprint.half))]
        yaw = float(np.arctan2(axis[1], axis[0]))
    else:
        yaw = np.pi / 2
    direction = np.array([np.cos(yaw), np.sin(yaw)])
    if box is not None and row[-1] > 0:
        # The row is squeezed into the container's footprint: every object's centre stays
        # over the inside, a wall and its own half size in from the side (a long row in a
        # container near the table's edge would end outside it, or outside the workspace).
        reach = float(box.footprint.half @ np.abs(box.footprint.axes @ direction))
        room = reach - WALL_MARGIN_M - max(radii)
        squeeze = room / (row[-1] / 2)
        if squeeze < 1.0 and len(names) > 2:
            return _packed(facts, names, box, radii, index)
        positions = positions * float(np.clip(squeeze, 0.0, 1.0))
        if box.roundness > ROUND_CONTAINER:
            # other bars than the row's may come down turned any way: compact, at full length
            items = [
                _item(facts, n)
                if facts.object_in(n) == bar
                else replace(_item(facts, n), bar=False)
                for n in names
            ]
            inside = float(box.footprint.half.min()) - STRIP_WALL_M
            positions = positions + centre_row(positions, items, inside)
    distance = float(positions[index])
    return (distance * float(direction[0]), distance * float(direction[1])), None


ROUND_CONTAINER = 0.85
"""A container whose footprint's narrow/wide ratio exceeds this is round (a bowl measured from
noisy depth reads about 0.9; a square box 0.71)."""
STRIP_WALL_M = 0.01
"""Objects laid out in strips or slid in a round container keep this far in from the
footprint's side (m): a wall's thickness and a little depth noise."""
STRIP_GAP_M = 0.008
"""Strips in a container stand at least this far apart (m)."""


def _packed(
    facts: SceneFacts, names: list[str], box: ObjectExtents, radii: list[float], index: int
) -> tuple[tuple[float, float], float | None]:
    """Strips when they fit (bars turned along the long side), else the grid."""
    items = [_item(facts, n) for n in names]
    inside = np.maximum(box.footprint.half - STRIP_WALL_M, 0.0)
    centres = strip_layout(inside, items, STRIP_GAP_M)
    if centres is None:
        return _grid_slot(box, radii, index), None
    offset = centres[index] @ box.footprint.axes
    yaw = None
    if items[index].bar:
        across = box.footprint.axes[1 - int(np.argmax(box.footprint.half))]
        held = facts.object_in(names[index])
        grasp = float(grasp_yaw(facts, f"grasp_yaw_{slug(held)}")[0])  # type: ignore[arg-type]
        yaw = pinch_angle(float(np.arctan2(across[1], across[0])), grasp)
    return (float(offset[0]), float(offset[1])), yaw


def place_yaw(facts: SceneFacts, name: str) -> Rule:
    """The pinch's direction over the target: across the typo's row for a block put into it
    (the fingers then face no neighbour), a bar turned to lie along a box's long side when
    the objects put into it are laid out in strips (:func:`_layout`), else as grasped."""
    held = facts.object_in(name)
    if held is None:
        return round(facts.measure.pinch_yaw, 4), "rad", "keep the pinch as it is"
    grasp = float(grasp_yaw(facts, f"grasp_yaw_{slug(held)}")[0])  # type: ignore[arg-type]
    if facts.usages(f"slot_offset_{slug(held)}"):
        across = _row_normal(facts)
        yaw = pinch_angle(float(np.arctan2(across[1], across[0])), grasp)
        return round(yaw, 4), "rad", "pinch across the row: the fingers face no neighbour"
    offset_name = f"place_offset_{slug(held)}"
    reference = facts.reference_of(offset_name)
    target = facts.object_in(reference) if reference else None
    yaw = _layout(facts, offset_name, target)[1] if target else None
    if yaw is not None:
        return round(yaw, 4), "rad", f"turned so the {held} lies along the {target}'s long side"
    return round(grasp, 4), "rad", "keep the pinch as it was grasped"


def _grid_slot(box: ObjectExtents, radii: list[float], index: int) -> tuple[float, float]:
    """(x, y) offset from the container's centre of the ``index``-th of objects of half
    sizes ``radii`` that do not fit in one row: the cells of the grid over its inside (a wall
    in from each side) whose smallest cell leaves the most room around the largest object,
    filled row by row."""
    inside = np.maximum(box.footprint.half - WALL_MARGIN_M, 0.0)
    count, largest = len(radii), max(radii)

    def room(shape: tuple[int, int]) -> float:
        return float(min(2 * inside[0] / shape[0], 2 * inside[1] / shape[1])) - 2 * largest

    shapes = [(a, -(-count // a)) for a in range(1, count + 1)]
    cells = max(shapes, key=room)
    cell = 2 * inside / np.array(cells, dtype=float)
    position = np.array([index % cells[0], index // cells[0]], dtype=float)
    local = -inside + (position + 0.5) * cell
    offset = local @ box.footprint.axes  # from the footprint's centre, as the row's
    return float(offset[0]), float(offset[1])


def release_height(facts: SceneFacts, name: str) -> Rule:
    """Let go just above the target: into a container at its rim, onto a support at rest."""
    held, control = _carried(facts, name)
    reference = facts.reference_of(name)
    target = facts.object_in(reference) if reference else None
    held_size = facts.size(held) if held else None
    target_size = facts.size(target) if target else None
    ref_z = facts.keypoint_z(reference) if reference else None
    kp_z = facts.keypoint_z(control) if control else None
    if held_size is None or target_size is None or ref_z is None or kp_z is None:
        return 0.03, "m", "let go 3 cm above the target"
    below = kp_z - held_size.underside_z
    if reference and reference.endswith(("rim_center", "inside_center")):
        z = target_size.top_z - ref_z + below + 0.01
        return round(z, 4), "m", f"its bottom 1 cm above the {target}'s rim"
    # beside an object standing on the same support: at rest height, 4 mm above it
    z = target_size.support_z - ref_z + below + MARGIN
    return round(z, 4), "m", "its bottom 4 mm above the table"


def _row_offset(facts: SceneFacts, name: str, extra_x: float) -> Rule:
    reference = facts.reference_of(name)
    neighbour = facts.object_in(reference) if reference else None
    held, control = _carried(facts, name)
    typo = find_typo(facts.measure)
    slot = facts.measure.size(typo.wrong).center
    anchor = facts.measure.size(neighbour or typo.neighbour).center
    below = _held_below_keypoint(facts, held, control) if held else 0.03
    top = max(facts.measure.size(label).top_z for label in typo.row)
    ref_z = facts.keypoint_z(reference) if reference else anchor[2]
    z = top - ref_z + below + 0.02
    dx, dy = (slot - anchor)[:2]
    return _vector(z, float(dx) + extra_x, float(dy)), "m", "over the wrong block's place"


def _row_normal(facts: SceneFacts) -> np.ndarray:
    """Unit horizontal direction across the typo's row of blocks (the principal direction
    of their centres, turned 90°)."""
    typo = find_typo(facts.measure)
    centres = np.array([facts.measure.size(label).center[:2] for label in typo.row])
    _, _, vt = np.linalg.svd(centres - centres.mean(axis=0))
    along = vt[0]
    return np.array([-along[1], along[0]])


def slot_offset(facts: SceneFacts, name: str) -> Rule:
    """Over the place the wrong letter block leaves in the row (measured from its neighbour)."""
    value, unit, _ = _row_offset(facts, name, 0.0)
    return value, unit, "over the place the wrong block leaves in the row"


ASIDE_DISTANCE_M = (0.10, 0.13, 0.16, 0.19, 0.22)
"""How far from its place in the row a block is set aside (m), nearest first."""
ASIDE_TURNS_DEG = (0, 20, -20, 40, -40, 60, -60)
"""Directions tried for setting a block aside, turned from toward the robot (−x), in order;
never along the row, where it would read as a letter of the word."""
ASIDE_FINGER_ROOM_M = (0.03, 0.01)
"""The open fingers reach this far beyond the block's footprint as they let it go (m; along
the pinch, across it)."""
ASIDE_LOW_M = 0.01
"""Observed points this little above the table (depth noise, a sheet of paper) do not count."""


def _aside_spot(facts: SceneFacts, block: str, slot: np.ndarray) -> tuple[np.ndarray, str]:
    """Where (world x, y) ``block`` is set down out of the row: the first spot, nearest first
    and toward the robot first, where no observed point of anything else stands higher than
    :data:`ASIDE_LOW_M` over the block's footprint grown by the open fingers (the pinch
    keeps the grasp's direction while carried). A real table has a mug or a sponge just where
    a fixed offset would put it."""
    toward_robot = slot + np.array([-ASIDE_DISTANCE_M[0], 0.0])
    size = facts.size(block)
    if size is None:
        return toward_robot, "10 cm toward the robot"
    yaw = float(grasp_yaw(facts, f"grasp_yaw_{slug(block)}")[0])  # type: ignore[arg-type]
    half = (
        size.length_m / 2 + ASIDE_FINGER_ROOM_M[0],
        size.length_m / 2 + ASIDE_FINGER_ROOM_M[1],
    )
    low = size.support_z + ASIDE_LOW_M
    for distance in ASIDE_DISTANCE_M:
        for turn in ASIDE_TURNS_DEG:
            heading = np.pi + np.radians(turn)
            spot = slot + distance * np.array([np.cos(heading), np.sin(heading)])
            top = facts.measure.obstacle_height(block, spot, yaw, (0.0,), half_m=half)
            if top <= low:
                where = "toward the robot" if turn == 0 else f"{turn:+d}° from toward the robot"
                return spot, f"{distance * 100:.0f} cm {where}, on bare table"
    return toward_robot, "10 cm toward the robot (no bare spot)"


OUT_OF_BAND_MARGIN_M = 0.03
"""An object moved out of the hand's way in front of a button comes down with its side this
far beyond the band the hand and wrist pass through (m)."""
OUT_OF_BAND_STEPS_M = (0.0, 0.03, 0.06, 0.09)
"""Further out along the face tried, nearest first, where the first spot is not bare."""


def _out_of_the_way(facts: SceneFacts, name: str) -> Rule:
    """Beside the band the hand passes through to reach the button (along the face it sits
    on, the side the object stands on first), on bare table within reach, carried at the
    height it was lifted to."""
    held, reference = facts.object_in(name), facts.reference_of(name)
    size = facts.size(held) if held else None
    target = facts.object_in(reference) if reference else None
    target_size = facts.size(target) if target else None
    view = button_view_of(facts)
    grasp_point = facts.reference_of(f"grasp_offset_{slug(held)}") if held else None
    kp_z = facts.keypoint_z(grasp_point) if grasp_point else None
    ref_z = facts.keypoint_z(reference) if reference else None
    if None in (held, size, target_size, view, kp_z, ref_z):
        return _vector(0.1), "m", "out of the way is not measured: 10 cm up where it stands"
    assert size is not None and target_size is not None and view is not None and held
    centre = np.asarray(size.center[:2], dtype=float)
    along = np.array([-view.normal[1], view.normal[0]])
    side = float((centre - view.front[:2]) @ along)
    yaw = float(grasp_yaw(facts, f"grasp_yaw_{slug(held)}")[0])  # type: ignore[arg-type]
    radius = size.length_m / 2
    half = (radius + ASIDE_FINGER_ROOM_M[0], radius + ASIDE_FINGER_ROOM_M[1])
    z = float(kp_z) + float(lift_height(facts, "lift_height")[0]) - float(ref_z)  # type: ignore[arg-type]
    first = 1.0 if side >= 0 else -1.0
    for sign in (first, -first):
        for extra in OUT_OF_BAND_STEPS_M:
            reach = HAND_HALF_WIDTH_M + radius + OUT_OF_BAND_MARGIN_M + extra
            spot = centre + (sign * reach - side) * along
            bare = facts.measure.obstacle_height(held, spot, yaw, (0.0,), half_m=half)
            hover = np.array([*spot, size.top_z + CLEARANCE])
            if bare <= size.support_z + ASIDE_LOW_M and reachable_from_above(hover):
                shift = spot - np.asarray(target_size.center[:2], dtype=float)
                return (
                    _vector(z, float(shift[0]), float(shift[1])),
                    "m",
                    f"{abs(sign * reach - side) * 100:.0f} cm along the {target}'s face, "
                    "out of the hand's way to the button, on bare table",
                )
    shift = centre - np.asarray(target_size.center[:2], dtype=float)
    return (
        _vector(z, float(shift[0]), float(shift[1])),
        "m",
        "no bare spot out of the hand's way: put back where it stood",
    )


def aside_offset(facts: SceneFacts, name: str) -> Rule:
    """Out of the row onto bare table near the slot it came from (:func:`_aside_spot`); an
    object standing in front of a button out of the hand's way (:func:`_out_of_the_way`)."""
    if facts.family != "fix_typo":
        return _out_of_the_way(facts, name)
    value, unit, _ = _row_offset(facts, name, 0.0)
    typo = find_typo(facts.measure)
    slot = np.asarray(facts.measure.size(typo.wrong).center[:2], dtype=float)
    spot, why = _aside_spot(facts, typo.wrong, slot)
    shift = spot - slot
    value = _vector(value[2], value[0] + float(shift[0]), value[1] + float(shift[1]))
    return value, unit, f"set aside {why} from its place in the row"


def carry_speed(facts: SceneFacts, name: str) -> Rule:
    """Moderate with an object in hand; slow with an open container of contents or when
    asked to be gentle."""
    del name
    if facts.gentle or facts.family == "pour":
        return 0.06, "m/s", "slow: an open container with contents (or asked to be gentle)"
    return 0.12, "m/s", "moderate: the grasped object does not swing"


RELEASE_OPENING_M = 0.03
"""How much further apart the fingers open to let go of an object set down (m): each pad comes
1.5 cm off it, clear of its sides as the hand rises; the full opening (8.6 cm) would push into
an object standing beside it (a marker let go beside a can in a box: 31 N)."""


PICK_RULES: dict[str, RuleFn] = {
    "carry_speed": carry_speed,
    "approach_offset": approach_offset,
    "grasp_offset": grasp_offset,
    "grasp_yaw": grasp_yaw,
    "place_yaw": place_yaw,
    "lift_height": lift_height,
    "pickup_height": fixed(0.2, "m", "20 cm: well clear of where it rested"),
    "wall_clearance": wall_clearance,
    "place_offset": place_offset,
    "release_height": release_height,
    "slot_offset": slot_offset,
    "aside_offset": aside_offset,
    "retreat_height": fixed(0.1, "m", "10 cm straight up"),
    "release_opening": fixed(
        RELEASE_OPENING_M,
        "m",
        "the pads 1.5 cm off each side of what they let go: fully open they reach 4 cm "
        "further, into what stands beside it",
    ),
    "slow_speed": gentle(0.06, 0.04, "m/s", "slow near objects"),
}
"""Placeholder stem → rule."""
