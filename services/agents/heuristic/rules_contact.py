"""Parameter rules for contact, tools, turning and pouring.

Forces sit well inside the safety envelope and inside each task's useful window (an iron
presses 2–15 N, an eraser needs a firm 1.5 N or more); sizes come from the point clouds of
the objects and of the tool in hand. Values are SI, as ``(value, unit, rationale)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from common.contracts.errors import GroundingError
from common.lib.control.frames import task_frame
from common.lib.perception.extents import ObjectExtents
from common.lib.perception.held import tool_frame
from common.lib.perception.masks import dilate
from common.lib.perception.words import slug
from services.agents.heuristic.measure import PALM_HALF_M, SceneMeasure
from services.agents.heuristic.reach import reachable_from_above
from services.agents.heuristic.scene_facts import Rule, RuleFn, SceneFacts, fixed, gentle

UNSCREW_TURNS = 2.25
"""Turns the unscrewing strokes add up to: a nut comes off a short thread in about two."""
PEAK_TO_MEAN = 1.875
"""Peak/mean speed of the minimum-jerk profiles the executor follows."""


def _object(facts: SceneFacts, name: str) -> str | None:
    return facts.object_in(name)


# --- drawer -----------------------------------------------------------------------------------


def _drawer_reference(facts: SceneFacts, name: str) -> tuple[float | None, float | None]:
    """(keypoint z, top of the furniture the drawer slides into) for a drawer placeholder."""
    reference = facts.reference_of(name)
    kp_z = facts.keypoint_z(reference) if reference else None
    housing = next((label for label in facts.measure.labels if "cabinet" in label), None)
    drawer = facts.object_in(reference) if reference else None
    size = facts.size(housing or drawer) if (housing or drawer) else None
    return kp_z, size.top_z if size else None


def above_drawer(facts: SceneFacts, name: str) -> Rule:
    kp_z, top = _drawer_reference(facts, name)
    if kp_z is None or top is None:
        return 0.12, "m", "12 cm above the drawer front"
    return round(top + 0.05 - kp_z, 4), "m", "fingertips above the cabinet top on the way in"


STANDOFF_M = 0.06
"""The TCP waits this far in front of a drawer's face before pushing (m)."""
BESIDE_OPTIONS_M = (0.08, -0.08, 0.10, -0.10)
"""Sideways offsets along a drawer's face tried for the hand, in order (m): 8 cm clears a
handle up to 14 cm long; either side of it, a little further if need be."""
BESIDE_LOW_M = 0.01
"""What stands lower than this above the table in front of the face does not count (m)."""
BACK_OFF_M = 0.08
"""Once the drawer is shut the TCP backs this far away from its face (m)."""
PUSH_PALM_ABOVE_TOP_M = 0.0
"""Height of the TCP over the drawer's top while it pushes, for the reach check (m)."""


def _front_normal(facts: SceneFacts, drawer: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(midpoint of the drawer's front side, its outward normal), base xy: of the
    footprint's sides, the one facing the camera most (a front is seen)."""
    size = facts.size(drawer)
    if size is None:
        return None
    toward = facts.measure.cloud.camera[:2] - size.footprint.center
    return size.footprint.side_midpoint(toward)


def beside_handle(facts: SceneFacts, name: str) -> Rule:
    """Sideways along the drawer's face from its centre (the first of
    :data:`BESIDE_OPTIONS_M`) where the palm, held in front of the face, comes down over
    no observed point of anything but the drawer and its cabinet higher than
    :data:`BESIDE_LOW_M` (a bottle standing in front of the cabinet), and the arm reaches
    it and the point it backs off to."""
    reference = facts.reference_of(name)
    drawer = facts.object_in(reference) if reference else None
    front = _front_normal(facts, drawer) if drawer else None
    size = facts.size(drawer) if drawer else None
    default = BESIDE_OPTIONS_M[0], "m", "8 cm to the side: clear of a handle up to 14 cm long"
    if front is None or size is None:
        return default
    middle, normal = front
    tangent = np.array([-normal[1], normal[0]])  # crossprod(world_z, normal)
    yaw = math.atan2(normal[1], normal[0])  # the pinch runs along the normal
    cabinets = tuple(label for label in facts.measure.labels if "cabinet" in label)
    hand_z = size.top_z + PUSH_PALM_ABOVE_TOP_M
    for beside in BESIDE_OPTIONS_M:
        xy = middle + STANDOFF_M * normal + beside * tangent
        backed_off = middle + BACK_OFF_M * normal + beside * tangent
        reachable = all(reachable_from_above(np.array([*p, hand_z])) for p in (xy, backed_off))
        top = facts.measure.obstacle_height(drawer, xy, yaw, (0.0,), cabinets, half_m=PALM_HALF_M)
        if reachable and top <= size.support_z + BESIDE_LOW_M:
            if beside == BESIDE_OPTIONS_M[0]:
                return default
            return beside, "m", f"{beside * 100:+.0f} cm along the face: the other side is taken"
    return default


def push_height(facts: SceneFacts, name: str) -> Rule:
    """Fingers on the drawer front, palm above the cabinet top (it passes over it)."""
    kp_z, top = _drawer_reference(facts, name)
    if kp_z is None or top is None:
        return 0.045, "m", "4.5 cm above the drawer front's centre"
    tcp_z = top - 0.035 + 0.006
    return round(tcp_z - kp_z, 4), "m", "palm just above the cabinet top, fingers on the front"


# --- button, eraser, iron, knife, brush -------------------------------------------------------


def press_force(facts: SceneFacts, name: str) -> Rule:
    del name
    if facts.family == "press_button":
        return 6.0, "N", "enough to push a button's spring most of its travel"
    force = 4.0 if facts.gentle else 5.0
    return force, "N", "firm enough to wipe, gentle on the board"


BUTTON_STANDOFF_M = 0.045
"""TCP in front of the button face before pressing: the fingertips (15 mm beyond the TCP)
stop about 3 cm short of it."""
BUTTON_CLEAR_M = 0.15
"""Least distance out along the approach axis, from the standoff, where the hand turns to
point at the button: the palm and fingers (15 cm from the flange to the fingertips) are
clear of its face there."""
BUTTON_PITCH_RANGE_RAD = (math.radians(40.0), math.radians(55.0))
"""The approach axis is pitched down from the button's inward normal by 40–55°: at 40° or
more it is well off the horizontal across the arm's plane, where it would lie along the
first wrist joint's axis (a singular wrist). Pitched by p, the palm's upper edge (3 cm from
the axis, 3.5 cm behind the TCP, 5 cm behind the fingertips) lies 0.05 cos p − 0.03 sin p
in front of the fingertips, toward the face above the button: 4 mm at 55°, so it stays off
the face with the button pushed in flush and the measured normal off by 4° (the realistic
grounding's p95; each degree moves the edge 1 mm); at 64° the palm struck the housing of a
pushed-in button (31 N)."""
HAND_CLEARANCE_M = 0.05
"""Least distance from the TCP's line in to the button to anything standing in front of it:
the palm reaches 3 cm off that line and the wrist 4 cm, plus a margin for depth noise."""
HAND_HALF_WIDTH_M = 0.1
"""Half width of the band in front of the button the hand and wrist pass through (the palm
is 11 cm wide along the pinch, the wrist links beside it)."""
TURN_CLEARANCE_M = 0.08
"""The TCP turns this high above anything standing in front of the button."""
TURN_REACH_M = 0.1
"""Where the hand turns, the palm and wrist reach this far beyond the TCP (out along the
normal)."""
BUTTON_CLEAR_MAX_M = 0.3
"""The farthest out along the approach axis the hand turns (the arm's reach)."""
ARM_SPAN_M = 0.45
"""How far behind the TCP, along its line, the hand, wrist and forearm count as in the way."""


@dataclass(frozen=True)
class ButtonView:
    """What the camera shows in front of a button: its face point (x, y, z), the outward
    horizontal normal of the face it sits on (of the ``housing``), the other objects' points
    in the button's frame (out along the normal, along the face, up; m) and the label of
    each."""

    front: np.ndarray
    normal: np.ndarray
    obstacles: np.ndarray
    owners: tuple[str, ...]
    housing: str = ""


SizeOf = Callable[[str], "ObjectExtents | None"]


def _housing_normal(
    measure: SceneMeasure, size_of: SizeOf, button: str, centre: np.ndarray
) -> tuple[str, np.ndarray]:
    """The object the button sits on (its footprint nearest the button) and the outward
    normal of the footprint side the button is on."""
    best = None
    for label in measure.labels:
        if label in (button, "table", "robot"):
            continue
        size = size_of(label)
        if size is None:
            continue
        rect = size.footprint
        local = rect.local(centre[None, :])[0]
        outside = float(np.linalg.norm(np.maximum(np.abs(local) - rect.half, 0.0)))
        if best is None or outside < best[0]:
            best = (outside, label, rect, local)
    if best is None:
        raise GroundingError(f"nothing seen that the {button} sits on")
    _, label, rect, local = best
    sides = [
        (abs(sign * local[k] - rect.half[k]), sign * rect.axes[k])
        for k in range(2)
        for sign in (1.0, -1.0)
    ]
    return label, min(sides, key=lambda side: side[0])[1]


def button_view(
    measure: SceneMeasure,
    size_of: SizeOf,
    button: str,
    z: float,
    moved: tuple[str, ...] = (),
) -> ButtonView | None:
    """The view in front of ``button`` whose face point stands ``z`` high (m), leaving out
    the objects the plan ``moved`` out of the way first; None when the button or what it
    sits on is not measured."""
    size = size_of(button)
    if size is None:
        return None
    centre = np.asarray(size.footprint_center, dtype=float)
    try:
        housing, normal = _housing_normal(measure, size_of, button, centre)
    except GroundingError:
        return None
    along = np.array([-normal[1], normal[0]])
    others, owners = [], []
    for label in measure.labels:
        if label in (button, housing, "table", "robot", *moved):
            continue
        try:
            points = measure.points(label).points
        except GroundingError:
            continue
        relative = points - np.array([*centre, z])
        others.append(
            np.column_stack([relative[:, :2] @ normal, relative[:, :2] @ along, relative[:, 2]])
        )
        owners += [label] * len(points)
    obstacles = np.concatenate(others) if others else np.zeros((0, 3))
    return ButtonView(np.array([*centre, z]), normal, obstacles, tuple(owners), housing)


def button_view_of(facts: SceneFacts) -> ButtonView | None:
    """The view in front of the button the skill's way in (or out) is measured from."""
    reference = facts.reference_of("button_way_in") or facts.reference_of("button_way_out")
    button = facts.object_in(reference) if reference else None
    z = facts.keypoint_z(reference) if reference else None
    if button is None or z is None:
        return None
    moved = tuple(
        label for label in facts.measure.labels if facts.usages(f"aside_offset_{slug(label)}")
    )
    return button_view(facts.measure, facts.size, button, z, moved)


def _below_line(view: ButtonView, pitch: float) -> tuple[np.ndarray, np.ndarray]:
    """(N,) mask of the obstacle points in the hand's band near the TCP's pitched line in to
    the standoff, and (N,) how far each lies below that line (m; inf outside the mask)."""
    out, side = view.obstacles[:, 0], view.obstacles[:, 1]
    a, h = out - BUTTON_STANDOFF_M, view.obstacles[:, 2]
    behind = a * math.cos(pitch) + h * math.sin(pitch)
    below = a * math.sin(pitch) - h * math.cos(pitch)
    near = (np.abs(side) <= HAND_HALF_WIDTH_M) & (out > BUTTON_STANDOFF_M) & (behind <= ARM_SPAN_M)
    return near, np.where(near, below, math.inf)


def _in_the_way(view: ButtonView, pitch: float) -> tuple[float, np.ndarray]:
    """The least distance of the obstacles in the hand's band from the TCP's pitched line
    in to the standoff (inf when none), and the obstacles in the band."""
    out, side = view.obstacles[:, 0], view.obstacles[:, 1]
    band = view.obstacles[(np.abs(side) <= HAND_HALF_WIDTH_M) & (out > BUTTON_STANDOFF_M)]
    _, below = _below_line(view, pitch)
    return (float(below.min()) if len(below) else math.inf), band


def best_pitch(view: ButtonView) -> tuple[float, float]:
    """(pitch, clearance): the least pitch of :data:`BUTTON_PITCH_RANGE_RAD` (whole degrees)
    keeping the TCP's line :data:`HAND_CLEARANCE_M` over the obstacles, else the one with
    the most clearance."""
    low, high = BUTTON_PITCH_RANGE_RAD
    best = None
    for degrees in range(round(math.degrees(low)), round(math.degrees(high)) + 1):
        pitch = math.radians(degrees)
        clearance, _ = _in_the_way(view, pitch)
        if clearance >= HAND_CLEARANCE_M:
            return pitch, clearance
        if best is None or clearance > best[1]:
            best = (pitch, clearance)
    assert best is not None
    return best


PALM_OFF_LINE_M = 0.03
"""The palm reaches this far off the TCP's line in to the button (m): something nearer the
line than this at the best pitch is struck by the hand, whatever path leads there."""


def struck_in_front(view: ButtonView) -> tuple[float, tuple[str, ...]]:
    """The clearance at the best pitch (m) and the objects nearer the line than
    :data:`PALM_OFF_LINE_M` there, which the hand would strike: they must be moved first."""
    pitch, clearance = best_pitch(view)
    _, below = _below_line(view, pitch)
    hit = below < PALM_OFF_LINE_M
    return clearance, tuple(sorted({view.owners[i] for i in np.flatnonzero(hit)}))


def _pitch(facts: SceneFacts) -> tuple[float, str]:
    view = button_view_of(facts)
    if view is None:
        return BUTTON_PITCH_RANGE_RAD[0], "button or what it sits on not measured"
    pitch, clearance = best_pitch(view)
    if clearance >= HAND_CLEARANCE_M:
        return pitch, (
            "the lowest pitch keeping the hand and wrist "
            f"{min(clearance, 1.0) * 100:.0f} cm over what stands in front of the button"
        )
    return pitch, f"the most clearance over what stands in front ({clearance * 100:.0f} cm)"


def button_pitch(facts: SceneFacts, name: str) -> Rule:
    """Approach axis pitched down from the button's inward normal (see
    :data:`BUTTON_PITCH_RANGE_RAD`): the least pitch that keeps the TCP's line in to the button
    :data:`HAND_CLEARANCE_M` over the points of other objects in front of it."""
    del name
    pitch, why = _pitch(facts)
    return round(pitch, 4), "rad", why


def _clear_distance(facts: SceneFacts) -> tuple[float, float]:
    """(pitch, distance out along the pitched line from the standoff) where the hand turns:
    the least from :data:`BUTTON_CLEAR_M` to :data:`BUTTON_CLEAR_MAX_M` (1 cm steps) with the
    TCP :data:`TURN_CLEARANCE_M` over everything standing in the band up to
    :data:`TURN_REACH_M` beyond it (nearer the button, the pitch keeps the line clear)."""
    pitch, _ = _pitch(facts)
    view = button_view_of(facts)
    if view is None:
        return pitch, BUTTON_CLEAR_M
    _, band = _in_the_way(view, pitch)
    steps = round((BUTTON_CLEAR_MAX_M - BUTTON_CLEAR_M) / 0.01)
    for k in range(steps + 1):
        distance = BUTTON_CLEAR_M + 0.01 * k
        out = BUTTON_STANDOFF_M + distance * math.cos(pitch)
        near = band[band[:, 0] <= out + TURN_REACH_M]
        if not len(near) or float(np.percentile(near[:, 2], 99)) + TURN_CLEARANCE_M <= (
            distance * math.sin(pitch)
        ):
            return pitch, distance
    return pitch, BUTTON_CLEAR_MAX_M


STEEP_LEG_RAD = math.radians(20.0)
"""Where no pitch keeps the TCP's line :data:`HAND_CLEARANCE_M` over what stands in front,
the TCP comes in from the turn this much steeper than the hand points (as high, nearer the
face): the palm's lower edge (3 cm below the axis, 3.5 cm behind the TCP) then passes down
over what stands in front instead of sweeping along the line toward it (a can 11 cm out
and 4 cm above the button was struck, 39 N)."""
STEEP_LEG_MAX_RAD = math.radians(80.0)
"""The steepest leg in: short of straight down, which would put the turn over the button."""


def _clear_point(facts: SceneFacts) -> list[float]:
    """Where the hand turns, in the task frame of the button's normal (z out along it, y
    vertical: up or down as the frame's x, world x made perpendicular to the normal, falls):
    the clear distance up the pitched approach axis from the standoff (as high but on a
    :data:`STEEP_LEG_RAD` steeper line where the pitched one is not clear)."""
    pitch, distance = _clear_distance(facts)
    view = button_view_of(facts)
    normal = np.array([0.0, 1.0, 0.0]) if view is None else np.array([*view.normal, 0.0])
    up = float(task_frame(normal)[:, 1] @ np.array([0.0, 0.0, 1.0]))
    out = BUTTON_STANDOFF_M + distance * math.cos(pitch)
    rise = distance * math.sin(pitch)
    if view is not None and _in_the_way(view, pitch)[0] < HAND_CLEARANCE_M:
        steep = min(pitch + STEEP_LEG_RAD, STEEP_LEG_MAX_RAD)
        out = BUTTON_STANDOFF_M + rise / math.tan(steep)
    return [0.0, round(rise * up, 4), round(out, 4)]


def button_way_in(facts: SceneFacts, name: str) -> Rule:
    """In to the button: to where the hand turns, then straight in to the standoff."""
    del name
    return (
        [_clear_point(facts), [0.0, 0.0, BUTTON_STANDOFF_M]],
        "m",
        "turn up the pitched approach axis, over what stands in front, then in to the standoff",
    )


def button_way_out(facts: SceneFacts, name: str) -> Rule:
    """Back out: to the standoff, then up the pitched approach axis, clear of the face."""
    del name
    return (
        [[0.0, 0.0, BUTTON_STANDOFF_M], _clear_point(facts)],
        "m",
        "out along the normal, then up the approach axis, clear of the button",
    )


MARK_GROW_PX = 60
"""A mark's detected mask grows over at most this many pixels of its own colour: a 1–3 px
erosion of a stroke a few pixels wide leaves only its thickest parts in the mask (ten
pixels of a 13 cm scribble seen a metre away, at a grazing angle)."""
MARK_COLOUR_SHARE = 0.5
"""A pixel is the mark's colour when it is nearer the mask's median colour than this share
of the way to the colour of the surface around the mask."""
WIPE_MARGIN_M = 0.02
"""Beyond the mark's observed extent: the keypoint's error and the felt's tracking."""


def _grown_mark(facts: SceneFacts, label: str) -> tuple[np.ndarray, np.ndarray] | None:
    """The points of the mark ``label`` (its mask grown over neighbouring pixels of its own
    colour) and the mean of the mask's own points, or None when it is not visible."""
    observation = facts.measure.observation
    ids = [i for i, name in observation.labels.items() if name == label]
    seg = observation.segmentation
    mask = np.isin(seg, ids)
    if mask.sum() < 3:
        return None
    rgb = observation.rgb.astype(float)
    colour = np.median(rgb[mask], axis=0)
    ring = dilate(mask, 8) & ~dilate(mask, 2)  # mostly the surface around a thin mark
    if ring.sum() < 3:
        return None
    around = np.median(rgb[ring], axis=0)
    limit = MARK_COLOUR_SHARE * float(np.linalg.norm(colour - around))
    same = np.linalg.norm(rgb - colour, axis=-1) <= limit
    robots = [i for i, name in observation.labels.items() if name == "robot"]
    same &= ~np.isin(seg, robots)
    grown = mask.copy()
    for _ in range(MARK_GROW_PX):
        step = dilate(grown, 1) & same & ~grown
        if not step.any():
            break
        grown |= step
    points = facts.measure.cloud.points
    finite = np.isfinite(points[..., 0])
    own = points[mask & finite]
    if len(own) < 3:
        return None
    return points[grown & finite], own.mean(axis=0)


def spiral_radius(facts: SceneFacts, name: str) -> Rule:
    """Large enough that the tool's face, spiralling, covers the whole mark: the mark's
    extent (its points grown over its own colour) from its centre along the face's two
    axes (eef x and y, which the wipe keeps), less the face's half sizes, plus a margin."""
    reference = facts.reference_of(name)
    mark = facts.object_in(reference) if reference else None
    found = _grown_mark(facts, mark) if mark else None
    face = _face_size(facts)
    if found is None or face is None:
        return _spiral_from_sizes(facts, mark)
    points, centre = found
    rotation = tool_frame(facts.measure.observation).rotation
    offsets = (points - centre) @ rotation[:, :2]
    low, high = np.percentile(offsets, [2, 98], axis=0)
    half = np.maximum(np.abs(low), np.abs(high))
    need = float(np.max(half + WIPE_MARGIN_M - face / 2))
    radius = min(max(need, 0.03), 0.07)
    return (
        round(radius, 4),
        "m",
        (
            f"the mark reaches {half[0] * 100:.0f}×{half[1] * 100:.0f} cm from its centre along "
            f"the {face[0] * 100:.0f}×{face[1] * 100:.0f} cm face; the spiral plus the face "
            "covers it"
        ),
    )


def _face_size(facts: SceneFacts) -> np.ndarray | None:
    """Extent (m) of the held tool's working face along eef x and y, or None."""
    return facts.measure.working_face(facts.tool) if facts.tool else None


def _spiral_from_sizes(facts: SceneFacts, mark: str | None) -> Rule:
    """The spiral from the mark's and the tool's footprints (when the mark's pixels or the
    tool's face cannot be read)."""
    mark_size = facts.size(mark) if mark else None
    tool_size = facts.size(facts.tool) if facts.tool else None
    if mark_size is None:
        return 0.04, "m", "4 cm spiral"
    face_long = tool_size.length_m if tool_size else 0.04
    face_short = tool_size.width_m if tool_size else 0.04
    need = max(
        mark_size.length_m / 2 + 0.012 - face_long / 2,
        mark_size.width_m / 2 + 0.012 - face_short / 2,
    )
    radius = min(max(need, 0.03), 0.07)
    return (
        round(radius, 4),
        "m",
        (
            f"the mark spans {mark_size.length_m * 100:.0f}×{mark_size.width_m * 100:.0f} cm; the "
            "spiral plus the tool's face covers it"
        ),
    )


def wipe_duration(facts: SceneFacts, name: str) -> Rule:
    """Three spiral turns at about 3 cm/s."""
    radius = spiral_radius(facts, "spiral_radius")[0]
    length = 3 * math.pi * float(radius)  # three turns at the mean radius r/2
    return round(max(6.0, length / 0.03), 1), "s", "three turns at about 3 cm/s"


def cut_depth(facts: SceneFacts, name: str) -> Rule:
    """To 4 mm under the object's bottom: the board stops the blade there (within the 5 mm
    position tolerance), so the edge has passed the whole height."""
    reference = facts.reference_of(name)
    item = facts.object_in(reference) if reference else None
    size = facts.size(item) if item else None
    ref_z = facts.keypoint_z(reference) if reference else None
    if size is None or ref_z is None:
        return -0.05, "m", "5 cm below the top"
    depth = size.support_z - ref_z - 0.004
    return round(depth, 4), "m", f"through its {size.height_m * 100:.1f} cm onto the board"


BEHIND_STEP_M = 0.005
BEHIND_MARGIN_M = 0.005
"""The brush's footprint, checked for what stands under it, is this much larger all round."""
LOW_FRACTION = 0.4
"""Points under the brush's footprint lower than this fraction of the piece's height over
the table are the table (depth noise); higher ones something the brush would land on."""


def _brush_half_length(facts: SceneFacts) -> float | None:
    """Half the held brush's working face across the tool (m), None when not measured."""
    face = facts.measure.working_face(facts.tool) if facts.tool else None
    return None if face is None else float(face.max()) / 2


def _clear_behind(facts: SceneFacts, piece: str, base: float, half_brush: float) -> float | None:
    """The least distance from ``base`` on (5 mm steps, up to the brush's half length more)
    at which the brush comes down behind ``piece`` onto bare table: its footprint (the
    working face's length across the stroke, its width along it) over no observed point of
    anything but the piece and the brush higher than :data:`LOW_FRACTION` of the piece's
    height. Something low there (a piece the detector merged or missed, seen in the depth)
    is then swept along in front of the brush; something taller than the piece, or nothing
    clear in reach, gives None. The stroke runs from the dustpan's centre out through the
    piece (the lip is not measured here; it lies on the dustpan's side toward the pieces)."""
    pans = _dustpans(facts)
    piece_size = facts.size(piece)
    pan_size = facts.size(pans[0]) if pans else None
    half_length = _brush_half_length(facts) if facts.tool else None
    if piece_size is None or pan_size is None or half_length is None:
        return None
    centre = np.asarray(piece_size.footprint_center, dtype=float)
    away = centre - np.asarray(pan_size.footprint_center, dtype=float)
    if np.linalg.norm(away) < 1e-6:
        return None
    yaw = math.atan2(away[1], away[0])
    low = piece_size.support_z + LOW_FRACTION * piece_size.height_m
    pad = (half_brush + BEHIND_MARGIN_M, half_length + BEHIND_MARGIN_M)
    ignore = (facts.tool,) if facts.tool else ()
    for k in range(round(half_length / BEHIND_STEP_M) + 1):
        distance = base + k * BEHIND_STEP_M
        top = facts.measure.obstacle_height(piece, centre, yaw, (distance,), ignore, half_m=pad)
        if top <= low:
            return distance
        if top > piece_size.top_z + 0.01:
            return None
    return None


def behind_distance(facts: SceneFacts, name: str) -> Rule:
    """Brush behind the piece: the piece's half size plus the brush's half width plus 1.5 cm,
    or further out where the brush would come down on something low (:func:`_clear_behind`);
    along the line from the lip, of a spot turned around the piece where the skill turns its
    strokes (``stroke_aside_<piece>``, :func:`_stroke`)."""
    piece = _object(facts, name)
    distance, why = _behind_default(facts, piece)
    if piece and facts.usages("stroke_aside_" + name.removeprefix("behind_")):
        stroke = _stroke(facts, piece)
        if stroke.aside != 0.0:
            return stroke.along, "m", stroke.why
    return round(distance, 4), "m", why


def _behind_default(facts: SceneFacts, piece: str | None) -> tuple[float, str]:
    """The brush's distance behind ``piece`` on the line from the lip, and why."""
    piece_size = facts.size(piece) if piece else None
    half_piece = piece_size.length_m / 2 if piece_size else 0.015
    half_brush = _half_brush(facts)
    distance = half_piece + half_brush + 0.015
    clear = _clear_behind(facts, piece, distance, half_brush) if piece else None
    if clear is not None and clear > distance:
        return clear, "brush behind the piece and behind what lies low behind it"
    return distance, "brush just behind the piece, not on it"


STROKE_TURNS_DEG = (15, -15, 30, -30, 45, -45, 60, -60, 75, -75, 90, -90)
"""Where the brush cannot come down behind a piece on the straight line from the dustpan's
lip (something tall stands there), the brush comes down this far around the piece instead
(degrees about it, nearest first); the stroke still ends on the dustpan's axis."""
FACE_MARGIN_M = 0.02
"""A slanting stroke keeps the piece this far inside the ends of the brush's face."""
TALL_ABOVE_M = 0.01
"""Something whose points stand this much over a piece's top is too tall to push along."""
HAND_MARGIN_M = 0.03
"""Something tall counts as in the way this far out from the brush's face along the stroke:
the hand holding the brush (its palm 11 cm wide along the pinch, which lies along the
stroke) reaches past the bristles there."""
FACE_END_MARGIN_M = 0.02
"""Something tall counts as in the way this far past either end of the brush's face: the
face's length is measured from a view that may lose an end of it, a centimetre or two short
(a face measured 9.4 cm long came down with an end on a lemon the check had put past it)."""
TALL_MIN_POINTS = 5
"""Fewer points than this over a piece's top are depth noise (flying pixels), not an object."""


WALL_FRACTION = 0.5
"""The dustpan's points higher than this fraction of its height are its walls."""


@dataclass(frozen=True)
class _Stroke:
    """Where the brush comes down behind a piece, in the frame of the stroke's default line
    (along: from the dustpan's lip out through the piece; aside: across it, world z × along),
    and the brush's turn about world z from that line (rad)."""

    along: float
    aside: float
    turn: float
    why: str


def _lip_estimate(facts: SceneFacts, pan: str) -> tuple[np.ndarray, np.ndarray] | None:
    """:func:`_measure_lip`, once per dustpan (every stroke and finishing rule reads it)."""
    return facts.remembered(("lip", pan), lambda: _measure_lip(facts, pan))


def _measure_lip(facts: SceneFacts, pan: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(lip point, outward unit axis) of the dustpan, horizontal, from its footprint: the
    open side is the footprint side the pieces to sweep lie beyond (the placeholders
    ``behind_<piece>`` name them); its middle is the lip."""
    size = facts.size(pan)
    if size is None:
        return None
    rect = size.footprint
    try:
        points = facts.measure.points(pan).points
    except GroundingError:
        points = np.zeros((0, 3))
    walls = points[points[:, 2] > size.support_z + WALL_FRACTION * size.height_m, :2]
    centre = np.asarray(rect.center, dtype=float)
    pieces = [facts.object_in(p.name) for p in _behind_params(facts)]
    sizes = [facts.size(p) for p in pieces if p]
    spots = [np.asarray(s.footprint_center, dtype=float) - centre for s in sizes if s]
    if not spots:
        return None
    mean = np.mean([v / max(float(np.linalg.norm(v)), 1e-6) for v in spots], axis=0)
    best = max(
        ((k, sign) for k in range(2) for sign in (1.0, -1.0)),
        key=lambda ks: ks[1] * float(np.asarray(rect.axes[ks[0]]) @ mean),
    )
    out = best[1] * np.asarray(rect.axes[best[0]], dtype=float)
    reach = float(rect.half[best[0]])
    if len(walls) >= 10:  # the walls end at the lip; the ramp in front of it lies low
        reach = min(reach, float(np.percentile((walls - centre) @ out, 99)))
    return centre + reach * out, out


def _held_ceiling(facts: SceneFacts) -> float:
    """Points higher than this are the tool in hand, the hand or the arm (m): the held tool's
    face 2 cm down, where it hangs in the view the skill starts from."""
    return facts.tool_face_z(facts.tool) - 0.02 if facts.tool else math.inf


def _tall_in_way(
    facts: SceneFacts,
    excluded: str | tuple[str, ...],
    centre: np.ndarray,
    yaw: float,
    offsets,
    *,
    pad,
    limit: float,
) -> bool:
    """Whether anything but ``excluded`` (a piece, or several labels), the tool and the
    dustpan stands higher than ``limit`` under the brush's footprint ``pad`` at ``offsets``
    along ``yaw`` from ``centre``."""
    labels = (excluded,) if isinstance(excluded, str) else excluded
    high = facts.remembered(("high", labels, limit), lambda: _high_points(facts, labels, limit))
    if len(high) < TALL_MIN_POINTS:
        return False
    along = np.array([math.cos(yaw), math.sin(yaw)])
    relative = high[:, :2] - centre
    a, c = relative @ along, relative @ np.array([-along[1], along[0]])
    offsets = np.asarray(offsets, dtype=float)
    lo, hi = (offsets.min(), offsets.max()) if len(offsets) else (0.0, 0.0)
    under = (a >= lo - pad[0]) & (a <= hi + pad[0]) & (np.abs(c) <= pad[1])
    return int(under.sum()) >= TALL_MIN_POINTS


def _high_points(facts: SceneFacts, labels: tuple[str, ...], limit: float) -> np.ndarray:
    """The surface points (N×3, m) higher than ``limit`` of anything but ``labels`` (and
    their rims), the tool in hand, the dustpan and the table, under the held tool."""
    measure = facts.measure
    names = tuple(x for x in (*labels, facts.tool, *_dustpans(facts), "table") if x)
    points, segments = measure._surfaces
    ids = [sid for name in names for sid in measure.cloud.segment_ids(name)]
    z = points[:, 2]
    keep = ~np.isin(segments, ids) & (z > limit) & (z < _held_ceiling(facts))
    for label in labels:
        keep &= ~measure._rim(label)
    return points[keep]


def _dustpans(facts: SceneFacts) -> list[str]:
    """The visible labels that name a dustpan."""
    return [label for label in facts.measure.labels if "dustpan" in label.split()]


def _half_brush(facts: SceneFacts) -> float:
    """Half the held brush's width along its stroke (m; 2 cm when it is not measured)."""
    tool_size = facts.size(facts.tool) if facts.tool else None
    return tool_size.width_m / 2 if tool_size else 0.02


def _stroke(facts: SceneFacts, piece: str) -> _Stroke:
    """:func:`_find_stroke`, once per piece."""
    return facts.remembered(("stroke", piece), lambda: _find_stroke(facts, piece))


def _find_stroke(facts: SceneFacts, piece: str) -> _Stroke:
    """The brush behind ``piece`` on the line from the dustpan's lip (the default), or, where
    something taller than the piece stands where the brush comes down or along its way to
    the lip, the nearest other spot around the piece (:func:`_stroke_spots`: turned about it
    by :data:`STROKE_TURNS_DEG`, shifted along its face by :data:`STROKE_SHIFTS_M`) where the
    brush comes down on bare table, whose straight way to the stop before the lip is clear
    and whose face keeps the piece :data:`FACE_MARGIN_M` inside its ends."""
    distance = round(_behind_default(facts, piece)[0], 4)
    default = _Stroke(distance, 0.0, 0.0, "brush behind the piece on the line from the lip")
    pans = _dustpans(facts)
    piece_size = facts.size(piece)
    half_length = _brush_half_length(facts) if facts.tool else None
    lip = _lip_estimate(facts, pans[0]) if pans else None
    if piece_size is None or half_length is None or lip is None:
        return default
    lip_xy, out = lip
    centre = np.asarray(piece_size.footprint_center, dtype=float)
    away = centre - lip_xy
    if np.linalg.norm(away) < 1e-6:
        return default
    away /= np.linalg.norm(away)
    aside = np.array([-away[1], away[0]])
    stop = lip_xy + out * float(lip_stop(facts, "lip_stop")[0])
    half_brush = _half_brush(facts)
    pad = (half_brush + HAND_MARGIN_M, half_length + FACE_END_MARGIN_M)
    landing = (half_brush + BEHIND_MARGIN_M, half_length + FACE_END_MARGIN_M)
    limit = piece_size.top_z + TALL_ABOVE_M
    low = piece_size.support_z + LOW_FRACTION * piece_size.height_m

    def way(spot: np.ndarray) -> tuple[float, np.ndarray]:
        """The stroke's yaw from ``spot`` (pointing back from the stop) and its path."""
        back = spot - stop
        length = float(np.linalg.norm(back))
        return math.atan2(back[1], back[0]), -np.arange(
            0.0, max(length - half_brush, 0.0), BEHIND_STEP_M
        )

    yaw, path = way(centre + distance * away)
    if not _tall_in_way(facts, piece, centre + distance * away, yaw, path, pad=pad, limit=limit):
        return default
    landings = []  # the spots whose face meets the piece and that come down on bare table
    for degrees, shift in _stroke_spots():
        turn = math.radians(degrees)
        direction = math.cos(turn) * away + math.sin(turn) * aside
        spot = centre + distance * direction + shift * np.array([-direction[1], direction[0]])
        line = stop - spot
        line /= max(float(np.linalg.norm(line)), 1e-6)
        off = abs(float(line[0] * (centre - spot)[1] - line[1] * (centre - spot)[0]))
        ahead = float(line @ (centre - spot))
        if off > half_length - FACE_MARGIN_M or ahead < half_brush:
            continue
        yaw, path = way(spot)
        if not _tall_in_way(facts, piece, spot, yaw, (0.0,), pad=landing, limit=low):
            landings.append((degrees, shift, spot, yaw, path))
    # with the margins for the hand and a short-measured face, then with none: a way that
    # brushes past something tall is better than bringing the brush down on it
    for margins, pads in (("", pad), (" (no margin to spare)", (half_brush, half_length))):
        for degrees, shift, spot, yaw, path in landings:
            if _tall_in_way(facts, piece, spot, yaw, path, pad=pads, limit=limit):
                continue
            brush_turn = math.atan2(
                math.sin(yaw - math.atan2(away[1], away[0])),
                math.cos(yaw - math.atan2(away[1], away[0])),
            )
            return _Stroke(
                round(float((spot - centre) @ away), 4),
                round(float((spot - centre) @ aside), 4),
                round(brush_turn, 4),
                f"something tall stands behind the piece: the brush comes down {degrees}° "
                f"around it, {shift * 100:+.0f} cm along its face, on bare table, and strokes "
                f"straight to the dustpan's axis{margins}",
            )
    return _Stroke(
        distance, 0.0, 0.0, "nothing clearer around the piece than the line from the lip"
    )


STROKE_SHIFTS_M = (0.0, 0.01, -0.01, 0.02, -0.02, 0.03, -0.03, 0.04, -0.04)
"""Where the brush cannot come down behind a piece on the line from the lip, it may also come
down this far along its own face from the spot turned around the piece (m): the piece still
meets the face, off its middle."""


def _stroke_spots() -> list[tuple[int, float]]:
    """The turned and shifted spots :func:`_stroke` tries, nearest first: a 15° turn counts
    as much as a 1 cm shift."""
    spots = [(d, s) for d in (0, *STROKE_TURNS_DEG) for s in STROKE_SHIFTS_M if (d, s) != (0, 0)]
    return sorted(spots, key=lambda ds: abs(ds[0]) / 15 + abs(ds[1]) / 0.01)


def stroke_aside(facts: SceneFacts, name: str) -> Rule:
    """Brush behind the piece, across the line from the lip (:func:`_stroke`)."""
    piece = _object(facts, name)
    stroke = _stroke(facts, piece) if piece else None
    if stroke is None:
        return 0.0, "m", "on the line from the lip"
    return stroke.aside, "m", stroke.why


def stroke_turn(facts: SceneFacts, name: str) -> Rule:
    """The brush's turn from square to the line from the lip (:func:`_stroke`): square to
    its own straight way to the dustpan's axis."""
    piece = _object(facts, name)
    stroke = _stroke(facts, piece) if piece else None
    if stroke is None:
        return 0.0, "rad", "square to the line from the lip"
    return stroke.turn, "rad", stroke.why


SWEEP_HOVER_M = 0.05
"""The brush's face arrives this high over a piece when nothing tall is on its way there."""
HOVER_CLEAR_M = 0.04
"""Over anything tall on its way, the brush's face passes this much higher."""
CORRIDOR_MARGIN_M = 0.04
"""Something counts as on the brush's way when it is this much nearer than half the brush's
length to the straight line the brush travels (the hand and wrist beside it)."""


def sweep_hover(facts: SceneFacts, name: str) -> Rule:
    """The brush's face over the piece when it arrives behind it: :data:`SWEEP_HOVER_M`, or
    higher where something tall (over the piece's top) stands near the straight way there
    (from the tool where the skill's first approach starts, else from over the dustpan,
    where each stroke ends): :data:`HOVER_CLEAR_M` over the tallest of those."""
    piece = _object(facts, name)
    size = facts.size(piece) if piece else None
    pans = _dustpans(facts)
    pan = facts.size(pans[0]) if pans else None
    half_length = _brush_half_length(facts) if facts.tool else None
    if size is None or pan is None or half_length is None:
        return SWEEP_HOVER_M, "m", "5 cm over the piece"
    own = facts.usages(name)
    first = min(
        (
            u.step_index
            for p in facts.skill.parameters
            if p.name.startswith("sweep_hover_")
            for u in facts.usages(p.name)
        ),
        default=None,
    )
    tool = facts.size(facts.tool) if facts.tool else None
    if own and own[0].step_index == first and tool is not None:
        start = np.asarray(tool.footprint_center, dtype=float)
    else:
        start = np.asarray(pan.footprint_center, dtype=float)
    end = np.asarray(size.footprint_center, dtype=float)
    piece_z = facts.keypoint_z(facts.reference_of(name) or "") or size.mid_z
    return _hover_over_way(
        facts,
        start,
        end,
        floor_z=size.top_z + TALL_ABOVE_M,
        reference_z=piece_z,
        excluded=(piece, *pans),
        half_length=half_length,
    )


def _hover_over_way(
    facts: SceneFacts,
    start: np.ndarray,
    end: np.ndarray,
    *,
    floor_z: float,
    reference_z: float,
    excluded: tuple[str | None, ...],
    half_length: float,
) -> Rule:
    """The brush's face over ``reference_z`` on arriving at ``end`` from ``start`` (base
    frame xy): :data:`SWEEP_HOVER_M`, or :data:`HOVER_CLEAR_M` over the tallest thing
    higher than ``floor_z`` near the straight way (anything but ``excluded``, the tool in
    hand and the table)."""
    measure = facts.measure
    names = tuple(x for x in (*excluded, facts.tool, "table") if x)
    points, segments = measure._surfaces
    ids = [sid for label in names for sid in measure.cloud.segment_ids(label)]
    z = points[:, 2]
    high = points[~np.isin(segments, ids) & (z > floor_z) & (z < _held_ceiling(facts))]
    way = end - start
    length = float(np.linalg.norm(way))
    if len(high) < TALL_MIN_POINTS or length < 1e-6:
        return SWEEP_HOVER_M, "m", "5 cm over it: nothing tall on the way"
    unit = way / length
    relative = high[:, :2] - start
    t = np.clip(relative @ unit, 0.0, length)
    off = np.linalg.norm(relative - t[:, None] * unit, axis=1)
    near = high[off <= half_length + CORRIDOR_MARGIN_M]
    if len(near) < TALL_MIN_POINTS:
        return SWEEP_HOVER_M, "m", "5 cm over it: nothing tall on the way"
    top = float(np.sort(near[:, 2])[-TALL_MIN_POINTS])
    hover = max(SWEEP_HOVER_M, top + HOVER_CLEAR_M - reference_z)
    return round(hover, 4), "m", f"over something {top * 100:.0f} cm tall on the way"


LIP_CLEAR_M = 0.02
"""The brush's ends pass this far outside the dustpan's lip at the end of a slanting stroke."""


def lip_stop(facts: SceneFacts, name: str) -> Rule:
    """The brush stops this far before the lip, on the dustpan's axis: half the brush's
    length plus :data:`LIP_CLEAR_M`, so that a stroke coming in at a slant (the brush across
    it) does not catch a corner of the dustpan's walls with an end of the brush; the push
    straight in brings the piece the rest of the way. The length is the working face's
    across the tool (:func:`common.lib.perception.held.working_end`, whose ends the gripper's
    axis completes where the view loses one), at least its half width plus 3 cm."""
    half_brush = _half_brush(facts)
    stop = half_brush + 0.03
    face = facts.measure.working_face(facts.tool) if facts.tool else None
    if face is not None:
        stop = max(stop, float(face.max()) / 2 + LIP_CLEAR_M)
    return round(stop, 4), "m", "the brush's ends clear of the dustpan's walls, on its axis"


GATHER_OUTSIDE_M = 0.03
"""A gathering stroke starts with the brush this far outside the dustpan's side wall."""
GATHER_END_M = 0.02
"""A gathering stroke ends with the brush's face this far from the dustpan's axis: what it
brought along lies in front of the lip's middle, where the push straight in takes it."""


def _lip_and_width(facts: SceneFacts) -> tuple[np.ndarray, np.ndarray, float] | None:
    """(lip point, outward axis, half width across the axis) of the dustpan, measured."""
    pans = _dustpans(facts)
    lip = _lip_estimate(facts, pans[0]) if pans else None
    size = facts.size(pans[0]) if pans else None
    if lip is None or size is None:
        return None
    axes = np.asarray(size.footprint.axes, dtype=float)
    across_index = int(np.argmin(np.abs(axes @ lip[1])))
    return lip[0], lip[1], float(size.footprint.half[across_index])


def gather_out(facts: SceneFacts, name: str) -> Rule:
    """The brush's middle in front of the lip while gathering along it: half its face's
    length, :data:`LIP_CLEAR_M` and half :data:`FACE_END_MARGIN_M` (the face may be measured
    short at this end), so its near end passes clear of the side walls' ends."""
    del name
    half_length = _brush_half_length(facts) if facts.tool else None
    if half_length is None:
        return 0.09, "m", "9 cm in front of the lip: the brush's face was not measured"
    return (
        round(half_length + LIP_CLEAR_M + FACE_END_MARGIN_M / 2, 4),
        "m",
        "the brush's near end 3 cm in front of the lip, clear of the side walls' ends",
    )


def _gather_way(facts: SceneFacts, name: str) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(the brush's middle on the dustpan's axis in front of the lip while gathering, the
    unit direction from the axis toward the corner that ``name`` ends with — the right one,
    seen facing the dustpan's opening, lies along world z × the axis out —, the widest start
    beside the axis, half the brush's width), measured (base frame xy, m)."""
    measured = _lip_and_width(facts)
    assert measured is not None
    lip, out, half_width = measured
    right = np.array([-out[1], out[0]])
    toward = right if name.endswith("_right") else -right
    half_brush = _half_brush(facts)
    spot = lip + out * float(gather_out(facts, "gather_out")[0])
    return spot, toward, half_width + half_brush + GATHER_OUTSIDE_M, half_brush


def gather_start(facts: SceneFacts, name: str) -> Rule:
    """Where a gathering stroke starts, from the dustpan's axis: its measured half width, the
    brush's half width and :data:`GATHER_OUTSIDE_M` (beside the corner, not on what a stroke
    pushed there), or nearer the axis, down to just outside the side wall's line, where the
    brush would come down on something there or meet something taller than the pieces on its
    way (the pieces themselves will have moved); where nothing is clear, at its end (no
    gathering on that side)."""
    half_length = _brush_half_length(facts) if facts.tool else None
    end = float(gather_end(facts, "gather_end")[0])
    if _lip_and_width(facts) is None or half_length is None:
        return 0.14, "m", "14 cm beside the axis: the dustpan or the brush was not measured"
    spot, toward, widest, half_brush = _gather_way(facts, name)
    low, tall = _piece_heights(facts)
    swept = _swept(facts)
    footprint = (half_brush + BEHIND_MARGIN_M, half_length + FACE_END_MARGIN_M)
    yaw = math.atan2(-toward[1], -toward[0])  # the way the stroke goes, toward the axis
    lateral = widest
    # never inside the side wall's line: in front of the lip lies what the strokes left there
    while lateral >= widest - GATHER_OUTSIDE_M + BEHIND_MARGIN_M:
        at = spot + lateral * toward
        path = np.arange(0.0, lateral - end, BEHIND_STEP_M)
        if not _tall_in_way(
            facts, swept, at, yaw, (0.0,), pad=footprint, limit=low
        ) and not _tall_in_way(facts, swept, at, yaw, path, pad=footprint, limit=tall):
            why = "the brush 3 cm outside the dustpan's side wall"
            if lateral < widest:
                why = "the brush as far outside the side wall as it comes down on bare table"
            return round(lateral, 4), "m", why
        lateral -= BEHIND_STEP_M
    return round(end, 4), "m", "something stands beside the lip's corner: no gathering there"


def _swept(facts: SceneFacts) -> tuple[str, ...]:
    """The dustpan and the pieces the strokes sweep: where the finishing strokes come down,
    the pieces have left the places the view shows them at."""
    pieces = (facts.object_in(p.name) for p in _behind_params(facts))
    return tuple(dict.fromkeys(x for x in (*_dustpans(facts)[:1], *pieces) if x))


def _piece_heights(facts: SceneFacts) -> tuple[float, float]:
    """(the lowest, the tallest) height over which something counts as in the brush's way
    where it comes down (:data:`LOW_FRACTION` of the smallest piece) and along a stroke
    (:data:`TALL_ABOVE_M` over the tallest piece's top), m."""
    pieces = [facts.size(facts.object_in(p.name) or "") for p in _behind_params(facts)]
    sizes = [p for p in pieces if p is not None]
    low = min((p.support_z + LOW_FRACTION * p.height_m for p in sizes), default=0.006)
    tall = max((p.top_z for p in sizes), default=0.02) + TALL_ABOVE_M
    return low, tall


def _behind_params(facts: SceneFacts) -> list:
    """The skill's ``behind_<piece>`` placeholders: one per piece the sweep strokes."""
    return [p for p in facts.skill.parameters if p.name.startswith("behind_")]


def gather_hover(facts: SceneFacts, name: str) -> Rule:
    """The brush's face over the lip on arriving where a gathering stroke starts (from over
    the dustpan, where the last stroke ended): over anything tall on the way."""
    half_length = _brush_half_length(facts) if facts.tool else None
    if _lip_and_width(facts) is None or half_length is None:
        return SWEEP_HOVER_M, "m", "5 cm over the lip"
    spot, toward, _, _ = _gather_way(facts, name)
    side = name.removeprefix("gather_hover")
    lateral = float(gather_start(facts, "gather_start" + side)[0])
    pans = _dustpans(facts)
    pan = facts.size(pans[0])
    assert pan is not None  # _lip_and_width measured it
    start = np.asarray(pan.footprint_center, dtype=float)
    lip_z = pan.support_z
    return _hover_over_way(
        facts,
        start,
        spot + lateral * toward,
        floor_z=lip_z + 0.01,
        reference_z=lip_z,
        excluded=tuple(pans),
        half_length=half_length,
    )


PUSH_START_REACH_M = 0.1
"""The last push in may start this much further out than behind the gathered band, where
something stands there."""


def gather_push_start(facts: SceneFacts, name: str) -> Rule:
    """Where the push straight in after gathering starts, before the lip on the dustpan's
    axis: behind the band the gathering swept (its face's far end, :func:`gather_out` plus
    half its length), by the brush's half width and 1 cm, so that it comes down behind what
    it gathered — or further out, up to :data:`PUSH_START_REACH_M`, where the brush would
    come down on something there; else at the farthest spot short of the band, down to the
    first strokes' stop, where it comes down on bare table (the more of the band lies in
    front of it, the more of what was gathered it pushes in)."""
    del name
    half_length = _brush_half_length(facts) or 0.06
    half_brush = _half_brush(facts)
    behind = float(gather_out(facts, "gather_out")[0]) + half_length + half_brush + 0.01
    measured = _lip_and_width(facts)
    if measured is None:
        return round(behind, 4), "m", "behind the band the gathering swept"
    lip, out, _ = measured
    low, tall = _piece_heights(facts)
    swept = _swept(facts)
    footprint = (half_brush + BEHIND_MARGIN_M, half_length + FACE_END_MARGIN_M)
    hand = (half_brush + HAND_MARGIN_M, half_length + FACE_END_MARGIN_M)
    yaw = math.atan2(out[1], out[0])
    nearest = float(lip_stop(facts, "lip_stop")[0])
    far = np.arange(behind, behind + PUSH_START_REACH_M, BEHIND_STEP_M)
    near = np.arange(nearest, behind, BEHIND_STEP_M)[::-1]
    for distances, why in (
        (far, "the brush behind the band the gathering swept, on bare table"),
        (near, "the brush as far behind the band as it comes down on bare table"),
    ):
        for distance in distances:
            at = lip + float(distance) * out
            if not _tall_in_way(
                facts, swept, at, yaw, (0.0,), pad=footprint, limit=low
            ) and not _tall_in_way(facts, swept, at, yaw, (0.0,), pad=hand, limit=tall):
                return round(float(distance), 4), "m", why
    return round(behind, 4), "m", "behind the band the gathering swept (nothing clearer)"


def gather_end(facts: SceneFacts, name: str) -> Rule:
    """Where a gathering stroke ends: the brush's face :data:`GATHER_END_M` from the axis."""
    del name
    half_brush = _half_brush(facts)
    return round(half_brush + GATHER_END_M, 4), "m", "the brush's face 2 cm from the axis"


# --- turning and pouring ----------------------------------------------------------------------


def _strokes(facts: SceneFacts, name: str) -> int:
    return max(1, len(facts.usages(name)))


def turn_angles(facts: SceneFacts, name: str) -> Rule:
    strokes = _strokes(facts, name)
    angle = 2 * math.pi * UNSCREW_TURNS / strokes
    return [round(angle, 4)], "rad", f"{strokes} strokes add up to {UNSCREW_TURNS} turns"


def turn_back_angles(facts: SceneFacts, name: str) -> Rule:
    strokes = _strokes(facts, "turn_angles")
    angle = 2 * math.pi * UNSCREW_TURNS / strokes
    return [round(-angle, 4)], "rad", "back by one stroke, fingers open"


def turn_duration(facts: SceneFacts, name: str) -> Rule:
    del name
    strokes = _strokes(facts, "turn_angles")
    angle = 2 * math.pi * UNSCREW_TURNS / strokes
    peak = 1.2  # rad/s, under the envelope's 2 rad/s
    return round(max(2.0, PEAK_TO_MEAN * angle / peak), 1), "s", "peak turning rate 1.2 rad/s"


POUR_CLEARANCE = 0.2
"""The cup's rim centre is held this high over the target's rim while it tilts (m): the cup
and the gripper swing well clear of the target's walls."""


CONTACT_RULES: dict[str, RuleFn] = {
    "standoff": fixed(STANDOFF_M, "m", "6 cm in front of the face: fingers clear until pushing"),
    "beside_handle": beside_handle,
    "above_drawer": above_drawer,
    "push_height": push_height,
    "push_force": fixed(
        6.0, "N", "beats the slide's friction gently; converges when the drawer is shut"
    ),
    "back_off": fixed(BACK_OFF_M, "m", "8 cm back from the face"),
    "button_standoff": fixed(BUTTON_STANDOFF_M, "m", "fingertips 3 cm in front of the button"),
    "button_pitch": button_pitch,
    "button_way_in": button_way_in,
    "button_way_out": button_way_out,
    "press_force": press_force,
    "hover_height": fixed(0.05, "m", "tool face 5 cm off the surface before contact"),
    "contact_force": fixed(
        2.5, "N", "light: the tool comes down at about 4 cm/s and touches without a knock"
    ),
    "spiral_radius": spiral_radius,
    "wipe_duration": wipe_duration,
    "iron_force": fixed(
        3.5, "N", "light and steady: 2–15 N presses a cloth flat without dragging it"
    ),
    "iron_speed": gentle(0.05, 0.04, "m/s", "a steady stroke"),
    "cut_depth": cut_depth,
    "cut_force": fixed(
        8.0, "N", "firm: through soft food at a slow cut; converges when the board stops the blade"
    ),
    "cut_speed": fixed(0.04, "m/s", "a slow, even cut"),
    "behind": behind_distance,
    "stroke_aside": stroke_aside,
    "stroke_turn": stroke_turn,
    "sweep_hover": sweep_hover,
    "sweep_height": fixed(
        0.004, "m", "4 mm over the dustpan's floor: over its lip, under every piece's top"
    ),
    "sweep_force": fixed(
        1.5, "N", "light: the bristles stay on the table and ride up the ramp, pieces not crushed"
    ),
    "sweep_end": fixed(
        0.01, "m", "the brush stops just short of the dustpan's centre, the piece beyond it"
    ),
    "lip_stop": lip_stop,
    "gather_out": gather_out,
    "gather_start": gather_start,
    "gather_hover": gather_hover,
    "gather_push_start": gather_push_start,
    "gather_end": gather_end,
    "sweep_speed": fixed(0.06, "m/s", "slow enough that the pieces are pushed, not thrown"),
    "turn_angles": turn_angles,
    "turn_back_angles": turn_back_angles,
    "turn_duration": turn_duration,
    "upright_angles": fixed([0.0], "rad", "back to pointing straight down: the cup upright again"),
    "pour_duration": fixed(4.0, "s", "a slow, smooth tilt"),
}
"""Placeholder stem → rule."""
