"""Parameter rules of the pour: where the held cup is tilted, about which line, how far.

A cup held by its handle pours when it is tipped well past horizontal, so the gripper's
approach axis ends up pointing *up*: the arm's wrist then hangs below and behind the
gripper. Two things go wrong with a pour planned without the arm in mind:

* **A singular wrist.** On the way the approach axis passes through the horizontal. If it
  does so across the arm's vertical plane it is parallel to the first wrist joint's axis
  (UR wrist 2 at 0): the arm loses a direction, the impedance controller's force clamps
  and the step aborts. Tipped *in* the arm's plane (the tilt axis across the line from the
  robot's base to the target) the tilt is a bend of the wrist and stays well-conditioned.
  The approach axis is swung up and away from the base, so the flange comes back toward the
  base (a shorter reach: the elbow stays bent) and the cup's mouth tips toward the robot.
* **The wrist on something.** The wrist then hangs :data:`WRIST_CHAIN_M` behind the TCP
  along the approach axis, toward the base and below the cup: over a table top, the
  target's near wall or a mug standing there. Of the tilt directions within
  :data:`TURN_CANDIDATES_RAD` of the base-to-target line, the one whose corridor under the
  wrist holds the lowest things is taken, and the cup is held high enough that the wrist
  passes :data:`WRIST_MARGIN_M` over them (never lower than :data:`MIN_CLEARANCE_M` over
  the target's rim, never higher than :data:`MAX_CLEARANCE_M`).

The reach geometry is the arm's stated one (a UR5e: the wrist 3 offset d6 = 0.0996 m and the
wrist 2 offset d5 = 0.0997 m, wrist links about 90 mm across) and the gripper's (TCP 0.135 m
from the flange); the base frame is the world frame. Everything else is measured in the view.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from services.agents.heuristic.rules_pick import FINGER_BELOW_TCP, HOVER, MARGIN, PALM_ABOVE_TCP
from services.agents.heuristic.scene_facts import Rule, RuleFn, SceneFacts, fixed

POUR_TILTS_RAD = (-2.09, -2.36)
"""The tilt about eef x (the handle–axis line): through 120° to 135°, the cup's axis 45° below
horizontal at the end, so that the last of the contents rolls out too; negative swings the
approach axis away from the base once the tilt axis is turned by :func:`pour_yaw`."""
POUR_TILT_RAD = POUR_TILTS_RAD[-1]
WRIST_CHAIN_M = 0.135 + 0.0996
"""TCP to the second wrist joint along the approach axis (gripper + UR5e d6, m)."""
WRIST_OFFSET_M = 0.0997
"""Second to first wrist joint (UR5e d5, m): across the approach axis, below it here."""
WRIST_RADIUS_M = 0.045
"""Half the wrist links' diameter (m)."""
WRIST_MARGIN_M = 0.02
"""How far the wrist passes over what stands under it (m)."""
CORRIDOR_M = (0.03, 0.25, 0.10)
"""Where the wrist and the start of the forearm hang, seen from above: from this far to this
far behind the TCP (along the approach axis' horizontal part, reversed) and this far to each
side (the first wrist link reaches 12 cm along its axis), m."""
CONTENTS_RADIUS_M = 0.06
"""Points within this of the held cup's centre leave with it (its contents, m)."""
LEAD_M = 0.03
"""The rim centre is held this far past the target's middle, away from the base (m): the
contents slide out of the mouth along the cup's axis, which points back toward the robot, and
land a few centimetres short of where the rim is."""
MIN_CLEARANCE_M = 0.2
MAX_CLEARANCE_M = 0.3
"""The cup's rim centre over the target's rim (m): contents dropped from 30 cm still land in
a box; higher, they would bounce."""
TURN_CANDIDATES_RAD = tuple(math.radians(d) for d in (0, -15, 15, -30, 30, -45, 45))
"""Tilt directions tried, relative to the base-to-target line (first: preferred)."""


@dataclass(frozen=True)
class PourPlan:
    """The tilt direction and the rim's height over the target's rim."""

    approach_yaw: float  # direction of the approach axis' horizontal part at the end (rad)
    clearance: float  # m
    obstacle_z: float  # the highest thing under the wrist (m)
    why: str


def _held_at(facts: SceneFacts, name: str) -> str | None:
    for usage in facts.usages(name):
        held = facts.held_at(usage.step_index)
        if held is not None:
            return held
    return None


def _obstacles(facts: SceneFacts, held: str | None) -> np.ndarray:
    """Every valid point (N×3, m) not on the robot, the table, the held cup or in it."""
    cloud = facts.measure.cloud
    names = ["robot", "table"] + ([held] if held else [])
    ids = [sid for label in names for sid in cloud.segment_ids(label)]
    points = cloud.points
    mask = np.isfinite(points[..., 2]) & ~np.isin(facts.measure.observation.segmentation, ids)
    points = points[mask]
    size = facts.size(held) if held else None
    if size is not None:
        near = np.linalg.norm(points[:, :2] - size.footprint_center[:2], axis=1)
        points = points[near > CONTENTS_RADIUS_M]
    return points


def _handle_below_rim(facts: SceneFacts, held: str | None) -> float:
    """How far the rim centre is above the grasped handle (the TCP), m."""
    size = facts.size(held) if held else None
    return float(size.top_z - size.mid_z) if size is not None else 0.04


def plan_pour(facts: SceneFacts, target: str | None, held: str | None) -> PourPlan | None:
    """The pour of ``held`` into ``target`` (None: the target is not measured)."""
    size = facts.size(target) if target else None
    if size is None:
        return None
    points = _obstacles(facts, held)
    rise = _handle_below_rim(facts, held)
    centre = np.asarray(size.footprint_center[:2], dtype=float)
    bearing = math.atan2(centre[1], centre[0])
    elevation = -POUR_TILT_RAD - math.pi / 2  # of the approach axis at the end
    # the wrist's lowest point below the rim centre, and its corridor behind the TCP
    drop = (
        (WRIST_CHAIN_M - rise) * math.sin(elevation)
        + WRIST_OFFSET_M * math.cos(elevation)
        + WRIST_RADIUS_M
    )
    best = None
    for turn in TURN_CANDIDATES_RAD:
        yaw = bearing + turn
        ahead = np.array([math.cos(yaw), math.sin(yaw)])
        side = np.array([-ahead[1], ahead[0]])
        # TCP over the target: the rim is beside the handle (eef x = side) and below it
        tcp = centre + LEAD_M * ahead - 0.058 * side
        tcp = tcp + rise * math.cos(elevation) * ahead
        rel = points[:, :2] - tcp
        back, across = -(rel @ ahead), rel @ side
        near, far, half = CORRIDOR_M
        under = (back >= near) & (back <= far) & (np.abs(across) <= half)
        top = float(points[under, 2].max()) if under.any() else 0.0
        clearance = top + WRIST_MARGIN_M + drop - size.top_z
        if best is None or clearance < best[0] - 0.005:
            best = (clearance, yaw, top, turn)
    clearance, yaw, top, turn = best  # type: ignore[misc]
    held_high = min(MAX_CLEARANCE_M, max(MIN_CLEARANCE_M, clearance))
    why = (
        f"tilted toward the {target} away from the base ({math.degrees(turn):+.0f}° off its "
        f"bearing), the wrist {WRIST_MARGIN_M * 100:.0f} cm over what stands behind it "
        f"({top * 100:.0f} cm high)"
    )
    return PourPlan(approach_yaw=yaw, clearance=round(held_high, 4), obstacle_z=top, why=why)


def pour_yaw(facts: SceneFacts, name: str) -> Rule:
    """Direction of the tilt axis (eef x) over the target: across the chosen tilt direction
    (the approach axis then swings up toward ``approach_yaw``; see the module docstring)."""
    plan = plan_pour(facts, facts.object_in(name), _held_at(facts, name))
    if plan is None:
        return round(math.pi / 2, 4), "rad", "across the robot's front (target not measured)"
    across = plan.approach_yaw + math.pi / 2
    yaw = math.atan2(math.sin(across), math.cos(across))
    return round(yaw, 4), "rad", plan.why


def pour_offset(facts: SceneFacts, name: str) -> Rule:
    """The cup's rim centre over the middle of the target, high enough for the wrist."""
    reference = facts.reference_of(name)
    target = facts.object_in(reference) if reference else None
    plan = plan_pour(facts, target, _held_at(facts, name))
    if plan is None:
        why = "mouth over the middle, the cup clear of the walls"
        return [0.0, 0.0, MIN_CLEARANCE_M], "m", why
    lead = [LEAD_M * math.cos(plan.approach_yaw), LEAD_M * math.sin(plan.approach_yaw)]
    return (
        [round(lead[0], 4), round(lead[1], 4), plan.clearance],
        "m",
        f"the rim {LEAD_M * 100:.0f} cm past the middle, away from the base (the contents run "
        f"out toward the robot); {plan.why}",
    )


RIM_PALM_MARGIN_M = 0.008
"""The palm passes this far over the cup's rim when closing on its handle (m): the height is
measured from the rim itself (a few millimetres off at most), so little margin is needed and
the pads close on as much of the handle as the palm allows."""


def _cup(facts: SceneFacts, name: str):
    label = facts.object_in(name)
    return label, (facts.size(label) if label else None)


def handle_hover_height(facts: SceneFacts, name: str) -> Rule:
    """TCP over the rim centre before descending: fingertips :data:`HOVER` over the rim."""
    label = facts.object_in(name)
    z = FINGER_BELOW_TCP + HOVER
    return round(z, 4), "m", f"fingertips {HOVER * 100:.0f} cm above the {label or 'cup'}'s rim"


def handle_grasp_height(facts: SceneFacts, name: str) -> Rule:
    """TCP over the rim centre when closing on the handle: the palm just over the rim, the
    fingertips off the table, never above the handle's mid height."""
    label, size = _cup(facts, name)
    palm = -PALM_ABOVE_TCP + RIM_PALM_MARGIN_M
    if size is None:
        return round(palm, 4), "m", "the palm just over the rim"
    tcp_z = max(size.mid_z, size.support_z + FINGER_BELOW_TCP + MARGIN, size.top_z + palm)
    return (
        round(tcp_z - size.top_z, 4),
        "m",
        f"palm {RIM_PALM_MARGIN_M * 1000:.0f} mm over the {label}'s rim, the pads deep on the "
        "handle",
    )


PAD_HALF_WIDTH_M = 0.011
"""Half the finger pads' width across the pinch (22 mm pads, m)."""
WALL_GAP_M = 0.003
"""The pads' inner edges stay this far outside the cup's wall (m)."""
FACE_INSET_M = 0.005
"""The pads centre this far inside the handle's outer face, on its bar (m)."""


def handle_reach(facts: SceneFacts, name: str) -> Rule:
    """How far from the cup's axis the pads close on the handle: midway between just clear of
    the wall (the cup's radius, half its footprint's width, plus half a pad) and on the bar at
    the handle's far end (the footprint's length less the radius). Each alone errs with an
    eroded or dilated mask by the mask's error; their mean cancels it, as the two move
    oppositely."""
    label, size = _cup(facts, name)
    if size is None:
        return 0.055, "m", "5.5 cm from the cup's axis (the cup is not measured)"
    radius = size.width_m / 2
    inner = radius + PAD_HALF_WIDTH_M + WALL_GAP_M
    outer = size.length_m - radius - FACE_INSET_M
    reach = max(inner, (inner + outer) / 2)
    return (
        round(reach, 4),
        "m",
        f"the pads on the handle between the {label}'s wall ({inner * 100:.1f} cm) and its far "
        f"end ({outer * 100:.1f} cm)",
    )


POUR_RULES: dict[str, RuleFn] = {
    "handle_reach": handle_reach,
    "handle_hover_height": handle_hover_height,
    "handle_grasp_height": handle_grasp_height,
    "pour_yaw": pour_yaw,
    "pour_offset": pour_offset,
    "pour_angles": fixed(
        list(POUR_TILTS_RAD), "rad", "tipped 45° past horizontal: everything runs out"
    ),
}
"""Placeholder stem → rule."""
