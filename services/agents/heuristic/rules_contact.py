"""Parameter rules for contact, tools, turning and pouring.

Forces sit well inside the safety envelope and inside each task's useful window (an iron
presses 2–15 N, an eraser needs a firm 1.5 N or more); sizes come from the point clouds of
the objects and of the tool in hand. Values are SI, as ``(value, unit, rationale)``.
"""

from __future__ import annotations

import math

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


def spiral_radius(facts: SceneFacts, name: str) -> Rule:
    """Large enough that the tool's face, spiralling, covers the whole mark."""
    reference = facts.reference_of(name)
    mark = facts.object_in(reference) if reference else None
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


def behind_distance(facts: SceneFacts, name: str) -> Rule:
    """Brush behind the piece: the piece's half size plus the brush's half width plus 1.5 cm."""
    piece = _object(facts, name)
    piece_size = facts.size(piece) if piece else None
    tool_size = facts.size(facts.tool) if facts.tool else None
    half_piece = piece_size.length_m / 2 if piece_size else 0.015
    half_brush = tool_size.width_m / 2 if tool_size else 0.02
    distance = half_piece + half_brush + 0.015
    return round(distance, 4), "m", "brush just behind the piece, not on it"


def lip_stop(facts: SceneFacts, name: str) -> Rule:
    """The brush stops this far before the lip: the piece in front of it reaches the lip."""
    tool_size = facts.size(facts.tool) if facts.tool else None
    half_brush = tool_size.width_m / 2 if tool_size else 0.02
    return round(half_brush + 0.03, 4), "m", "the piece just in front of the lip"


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


POUR_TILTS_RAD = (-2.09, -2.36)
"""Tilts of a cup held by its handle, about the handle–axis line (eef x): 120° then 135°,
well past horizontal so that the contents run out (this sign turns the wrist away from the
forearm)."""
POUR_CLEARANCE = 0.2
"""The cup's rim centre is held this high over the target's rim while it tilts (m): the cup
and the gripper swing well clear of the target's walls."""


CONTACT_RULES: dict[str, RuleFn] = {
    "standoff": fixed(0.06, "m", "6 cm in front of the face: the fingers stay clear until pushing"),
    "beside_handle": fixed(0.08, "m", "8 cm to the side: clear of a handle up to 14 cm long"),
    "above_drawer": above_drawer,
    "push_height": push_height,
    "push_force": fixed(
        6.0, "N", "beats the slide's friction gently; converges when the drawer is shut"
    ),
    "back_off": fixed(0.08, "m", "8 cm back from the face"),
    "button_standoff": fixed(0.045, "m", "fingertips 3 cm in front of the button"),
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
    "cut_speed": fixed(0.04, "m/s", "a slow, even cut"),
    "behind": behind_distance,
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
    "sweep_speed": fixed(0.06, "m/s", "slow enough that the pieces are pushed, not thrown"),
    "turn_angles": turn_angles,
    "turn_back_angles": turn_back_angles,
    "turn_duration": turn_duration,
    "pour_angles": fixed(
        list(POUR_TILTS_RAD), "rad", "tipped well past horizontal so everything pours out"
    ),
    "pour_offset": fixed(
        [0.0, 0.0, POUR_CLEARANCE], "m", "mouth over the middle, the cup clear of the walls"
    ),
    "upright_angles": fixed([0.0], "rad", "back to pointing straight down: the cup upright again"),
    "pour_duration": fixed(4.0, "s", "a slow, smooth tilt"),
}
"""Placeholder stem → rule."""
