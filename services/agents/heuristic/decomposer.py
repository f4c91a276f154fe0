"""The heuristic Task Decomposer: the instruction's family → an ordered list of subtasks.

Each family has a plan (below) that names its phases with the actions of
:data:`.subtasks.ACTIONS` and the objects' labels, so that the Skill Generator — or a person
reading ``gta2 show`` — can tell what each phase does and to what. Objects come from the
instruction's words resolved against the visible labels (:mod:`.binding`); what only the
view can tell (which letter is wrong, which trash piece lies furthest out, whether a wall
stands in the way, which tool is in hand) comes from the observation.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from common.contracts.errors import AgentError
from common.contracts.observation import Observation
from common.contracts.skill import Decomposition, Goal, Subtask
from common.lib.perception.bulk import fitted_bulk
from common.lib.perception.pointcloud import SceneCloud
from common.lib.perception.words import slug, words_of
from common.lib.providers.base import CompletionRequest
from services.agents.heuristic.binding import Binding
from services.agents.heuristic.context import is_container
from services.agents.heuristic.families import recognise
from services.agents.heuristic.feedback import refine_decomposition
from services.agents.heuristic.measure import SceneMeasure
from services.agents.heuristic.reach import reachable_from_above
from services.agents.heuristic.rules_contact import button_view, struck_in_front
from services.agents.heuristic.rules_pick import ELONGATED, PALM_ABOVE_TCP
from services.agents.heuristic.typo import find_typo

UNSCREW_STROKES = 5
"""Strokes (grasp, turn, let go and turn back) the unscrewing plan uses."""


class Plan:
    """Subtasks being listed, with unique snake_case names."""

    def __init__(self) -> None:
        self.subtasks: list[Subtask] = []

    def add(self, name: str, description: str, goal: Goal | None = None) -> None:
        """Append a subtask; a repeated name gets a numeric suffix."""
        base, names, n = slug(name), {s.name for s in self.subtasks}, 2
        unique = base
        while unique in names:
            unique, n = f"{base}_{n}", n + 1
        self.subtasks.append(Subtask(name=unique, description=description, goal=goal))

    def pick(self, label: str, lift: str | None = None, into: str | None = None) -> None:
        """Approach, descend, grasp and lift ``label``; ``into``: the container it is picked
        for (the reach for it is the goal's, skipped when it is in there already)."""
        s = slug(label)
        goal = Goal(relation="inside", object=label, place=into) if into else None
        self.add(f"approach_{s}", f"Move the open gripper above the {label}.", goal)
        self.add(f"descend_to_{s}", f"Lower the open gripper around the {label}.", goal)
        self.add(f"grasp_{s}", f"Close the gripper on the {label}.", goal)
        self.add(f"lift_{s}", lift or f"Lift the {label} off the table.")

    def place(self, label: str, target: str, obstacle: str | None = None) -> None:
        """Carry ``label`` over ``target`` (clearing ``obstacle``), lower, release, retreat."""
        s, t = slug(label), slug(target)
        if obstacle is not None:
            self.add(
                f"lift_{s}_over_{slug(obstacle)}",
                f"Raise the {label} higher than the top of the {obstacle}.",
            )
        over = f" above the {obstacle}" if obstacle is not None else ""
        self.add(f"move_{s}_over_{t}", f"Carry the {label} over the {target}{over}.")
        self.add(f"lower_{s}_into_{t}", f"Lower the {label} into the {target}.")
        self.add(f"release_{s}", f"Open the gripper to let go of the {label}.")
        self.add(f"retreat_from_{t}", f"Move the gripper straight up, away from the {target}.")

    def set_down(self, label: str, called: str, move: tuple[str, str], lower: str) -> None:
        """Carry ``label`` (the texts call it ``called``) as ``move`` says (subtask name
        suffix, description), lower it onto the table as ``lower`` says, release, retreat."""
        s = slug(label)
        self.add(f"move_{s}_{move[0]}", move[1])
        self.add(f"lower_{s}", lower)
        self.add(f"release_{s}", f"Open the gripper to let go of {called}.")
        self.add(f"retreat_from_{s}", "Move the gripper straight up.")


def _place(b: Binding, plan: Plan) -> str:
    moved = b.moved_object()
    target = b.destination(moved)
    obstacle = b.obstacle()
    plan.pick(moved, into=target)
    plan.place(moved, target, obstacle)
    wall = f", lifting it over the {obstacle}" if obstacle else ""
    return f"Pick the {moved} up, carry it over the {target}{wall} and let it go inside."


def _pick_up(b: Binding, plan: Plan) -> str:
    moved = b.moved_object()
    plan.pick(moved, f"Lift the {moved} well up and hold it there.")
    return f"Grasp the {moved} and lift it clear of where it rests."


GRASP_CLEARANCE_M = 0.015
"""An object is graspable across its narrowest width when the open fingers clear it by this
(m): about 7 mm each side, the error of a body centre placed from one noisy view (the far
side is unseen) — a pad with less to spare comes down on the object's rim."""
OPEN_FINGERS_M = 0.02
"""Fingers further apart than this at capture are open: their distance is the widest grasp."""
APPROACH_ABOVE_TOP_M = 0.075
"""The TCP waits about this far above an object's top before coming down on it (m)."""


def _cannot_pick(b: Binding, item: str) -> str | None:
    """Why ``item`` cannot be picked up from above as this view shows it, or None."""
    size, opening = b.measure.size(item), b.measure.gripper_opening_m
    bulk = fitted_bulk(b.measure.cloud, item)
    # the narrower of the fitted bulk's width (it sees the far side) and the visible one (a
    # loose fit can swell): a dilated mask widens the one, a wrong shape model the other
    width = min(bulk.width_m, size.width_m) if bulk is not None else size.width_m
    open_at_capture = not b.measure.observation.robot_state.holding and opening > OPEN_FINGERS_M
    if open_at_capture and width > opening - GRASP_CLEARANCE_M:
        across, fingers = width * 100, opening * 100
        return (
            f"{across:.1f} cm across: the open fingers ({fingers:.1f} cm apart) would clear it "
            f"by less than {GRASP_CLEARANCE_M * 100:.1f} cm"
        )
    hover = np.array([*size.footprint_center, size.top_z + APPROACH_ABOVE_TOP_M])
    if not reachable_from_above(hover):
        distance = float(np.hypot(*size.footprint_center))
        return f"{distance:.2f} m from the robot's base, beyond the arm's reach from above"
    return None


def _cannot_carry(b: Binding, item: str, container: str) -> str | None:
    """Why ``item`` cannot be carried into ``container`` as this view shows them, or None."""
    why = _cannot_pick(b, item)
    if why is not None:
        return why
    size, inside = b.measure.size(item), b.measure.size(container)
    if size.width_m > inside.width_m or size.length_m > inside.length_m:
        return f"larger than the {container}'s opening"
    return None


def _place_order(b: Binding, item: str, target: str) -> tuple[bool, bool, float, str]:
    """When ``item`` goes into ``target``, among the others: an object that will stand
    higher above the rim than the hand lowering a later one passes over it goes last (a
    bottle standing in a box meets the palm coming down beside it), bars after the rest
    (lying, a bar covers much of the floor, and what comes down later would land on it), the
    rest shortest first (a tall object already standing there would be under the hand
    lowering a later, shorter one)."""
    size = b.measure.size(item)
    container = b.measure.size(target)
    towering = size.height_m > container.height_m + PALM_ABOVE_TCP + TOWER_MARGIN_M
    return towering, size.roundness < ELONGATED, size.height_m, item


TOWER_MARGIN_M = 0.01
"""An object standing in a container is in the way of the palm when its top rises this much
more than the palm's height above the TCP over the rim (m)."""


def _sort(b: Binding, plan: Plan) -> str:
    category, mine, other = b.category_split()
    items = [o for o in b.objects if not is_container(o) and o != b.tool]
    if not items:
        raise b.fail("which objects to sort")

    def order(item: str) -> tuple:
        target = mine if b.in_category(item, category) else other
        return (not b.in_category(item, category), *_place_order(b, item, target))

    ordered = sorted(items, key=order)
    left: list[str] = []
    for item in ordered:
        target = mine if b.in_category(item, category) else other
        reason = _cannot_carry(b, item, target)
        if reason is not None:
            left.append(f"the {item} ({reason})")
            continue
        plan.pick(item, into=target)
        plan.place(item, target)
    staying = f" Left where it is: {'; '.join(left)}." if left else ""
    return (
        f"Each {category} goes into the {mine}, every other object into the {other}, "
        f"one pick-and-place at a time.{staying}"
    )


def _close_drawer(b: Binding, plan: Plan) -> str:
    drawer = (b.with_words({"drawer"}) or [None])[0]
    if drawer is None:
        raise b.fail("which drawer to close")
    plan.add(
        f"approach_{slug(drawer)}_front",
        f"Move the closed gripper above and in front of the {drawer}'s front, beside its handle.",
    )
    plan.add(f"lower_in_front_of_{slug(drawer)}", f"Lower the gripper in front of the {drawer}.")
    plan.add(f"push_{slug(drawer)}_closed", f"Push the {drawer} in until it is shut.")
    plan.add("back_off", f"Move the gripper back, away from the {drawer}.")
    return f"Push the {drawer}'s front with the closed fingers until the {drawer} is shut."


def _clear_the_way(b: Binding, plan: Plan, button: str) -> str:
    """Subtasks that move aside what stands in front of ``button`` where the hand would
    strike it on its way in (:func:`.rules_contact.struck_in_front`), and what the rationale
    says of it."""
    size = b.measure.size_if_seen(button)
    view = (
        button_view(b.measure, b.measure.size_if_seen, button, float(size.center[2]))
        if size is not None
        else None
    )
    if view is None:
        return ""
    clearance, struck = struck_in_front(view)
    said = []
    for obstacle in struck:
        why = _cannot_pick(b, obstacle)
        if why is not None:
            said.append(f" The {obstacle} stands in front of the {button}, but is {why}.")
            continue
        housing = view.housing
        plan.pick(obstacle)
        plan.set_down(
            obstacle,
            f"the {obstacle}",
            ("aside", f"Carry the {obstacle} aside, out of the way in front of the {housing}."),
            f"Lower the {obstacle} onto the table beside the {housing}.",
        )
        said.append(
            f" The {obstacle} stands in front of the {button}: the hand would pass "
            f"{max(clearance, 0.0) * 100:.0f} cm over it, so it is moved aside first."
        )
    return "".join(said)


def _press_button(b: Binding, plan: Plan) -> str:
    button = (b.with_words({"button", "switch"}) or [None])[0]
    if button is None:
        raise b.fail("which button to press")
    cleared = _clear_the_way(b, plan, button)
    appliance = next((o for o in b.mentioned() if o != button), None)
    of = f" of the {appliance}" if appliance else ""
    s = slug(button)
    plan.add(f"approach_{s}", f"Point the closed gripper at the {button}{of} from in front of it.")
    plan.add(f"press_{s}", f"Push the {button} in until it stops.")
    plan.add("back_off", f"Move the gripper back from the {button}.")
    return f"Starting means pressing the {button}{of} with the closed fingers.{cleared}"


def _tool(b: Binding, needed: str) -> str:
    if b.tool is None:
        raise AgentError(
            f"{needed} needs a tool in the gripper, but the camera shows none in hand",
            hint="mount the tool in the gripper before submitting the task",
        )
    return b.tool


def _erase(b: Binding, plan: Plan) -> str:
    tool = _tool(b, "erasing")
    marks = [o for o in b.mentioned((tool,)) if "scribble" in words_of(o)]
    marks = marks or b.with_words({"scribble"})
    if not marks:
        raise b.fail("which scribble to erase")
    mark = marks[0]
    board = next((o for o in b.with_words({"whiteboard", "board"}) if o != mark), "board")
    plan.add(f"approach_{slug(mark)}", f"Hold the {tool} above the {mark}, facing the {board}.")
    plan.add(
        f"contact_{slug(board)}",
        f"Lower the {tool} onto the {board} over the {mark} until it presses on it.",
    )
    plan.add(
        f"erase_{slug(mark)}",
        f"Rub the {tool} over the {mark} in a spiral while pressing on the {board}.",
    )
    plan.add(f"lift_{slug(tool)}", f"Lift the {tool} off the {board}.")
    return f"Press the {tool} on the {board} and spiral over the {mark} until it is gone."


def _iron(b: Binding, plan: Plan) -> str:
    tool = _tool(b, "ironing")
    strips = b.mentioned((tool,))  # never another object in view: that is clutter
    if not strips:
        raise b.fail("what to iron")
    strip = strips[0]
    s = slug(strip)
    plan.add(f"approach_{s}", f"Hold the {tool} above the left end of the {strip}.")
    plan.add(
        f"lower_{slug(tool)}_onto_{s}",
        f"Lower the {tool} onto the left end of the {strip} until it presses on it.",
    )
    plan.add(f"iron_{s}", f"Slide the {tool} along the {strip} to its right end, pressing on it.")
    plan.add(f"lift_{slug(tool)}", f"Lift the {tool} off the {strip}.")
    return f"Press the {tool} on the {strip} and run it from one end to the other."


def _cut(b: Binding, plan: Plan) -> str:
    tool = _tool(b, "cutting")
    items = [o for o in b.mentioned((tool,)) if "board" not in words_of(o)]
    if not items:
        raise b.fail("what to cut")
    item = items[0]
    board = next((o for o in b.objects if "board" in words_of(o)), "table")
    s = slug(item)
    plan.add(f"approach_{s}", f"Hold the {tool} above the {item}, its blade across the {item}.")
    plan.add(f"cut_{s}", f"Push the {tool} down through the {item} onto the {board}.")
    plan.add(f"lift_{slug(tool)}", f"Lift the {tool} out of the {item}.")
    return f"One straight cut: the {tool}'s blade across the {item}, pushed down to the {board}."


def _sweep(b: Binding, plan: Plan) -> str:
    tool = _tool(b, "sweeping")
    pans = b.with_words({"dustpan"})
    if not pans:
        raise b.fail("where to sweep to")
    pan = pans[0]
    pieces = [o for o in b.with_words({"trash"}) if o not in (pan, tool)]
    if not pieces:
        raise b.fail("what to sweep")
    # the piece furthest from the dustpan first: later strokes start where earlier ones passed
    pieces.sort(key=lambda o: (-b.measure.distance_xy(o, pan), o))
    for piece in pieces:
        s = slug(piece)
        goal = Goal(relation="inside", object=piece, place=pan)
        plan.add(
            f"approach_behind_{s}",
            f"Hold the {tool} above the table behind {piece}, on its far side from the {pan}.",
            goal,
        )
        plan.add(
            f"lower_{slug(tool)}_behind_{s}",
            f"Lower the {tool} onto the table behind {piece}.",
            goal,
        )
        plan.add(
            f"sweep_{s}_to_{slug(pan)}_lip",
            f"Sweep {piece} along the table up to the {pan}'s lip, in line with the {pan}.",
            goal,
        )
        plan.add(f"push_{s}_into_{slug(pan)}", f"Push {piece} straight into the {pan}.", goal)
        plan.add(f"lift_{slug(tool)}_after_{s}", f"Lift the {tool} off the {pan}.")
    _gather_at_lip(plan, tool, pan)
    return (
        f"Sweep each piece up to the {pan}'s lip and then straight in (the brush enters square "
        "and centred, clear of the side walls), the one furthest out first; then gather what "
        f"a slanting stroke pushed aside to the corners of the {pan}'s lip toward its middle, "
        "from each side, and push it in."
    )


def _gather_at_lip(plan: Plan, tool: str, pan: str) -> None:
    """The finishing strokes of a sweep: from outside each corner of the dustpan's lip along
    the lip to its middle, the brush's length along the dustpan's axis (what lies in front of
    the lip beside the straight push in), then one more push straight in."""
    p, t = slug(pan), slug(tool)
    for side in ("left", "right"):
        plan.add(
            f"approach_{p}_{side}_corner",
            f"Hold the {tool} above the table just outside the {pan}'s {side} corner (seen "
            f"facing its opening), its length along the {pan}'s axis.",
        )
        plan.add(
            f"lower_{t}_outside_{p}_{side}_corner",
            f"Lower the {tool} onto the table outside the {pan}'s {side} corner.",
        )
        plan.add(
            f"gather_{side}_along_{p}_lip",
            f"Sweep along the front of the {pan}'s lip from outside its {side} corner to its "
            "middle.",
        )
        plan.add(f"lift_{t}_after_{side}_corner", f"Lift the {tool} off the table.")
    plan.add(
        f"approach_{p}_lip",
        f"Hold the {tool} above the table in front of the {pan}'s lip, on its axis.",
    )
    plan.add(f"lower_{t}_before_{p}_lip", f"Lower the {tool} onto the table before the lip.")
    plan.add(f"push_gathered_into_{p}", f"Push what lies before the lip straight into the {pan}.")
    plan.add(f"lift_{t}_off_{p}", f"Lift the {tool} off the {pan}.")


def _unscrew(b: Binding, plan: Plan) -> str:
    nuts = [o for o in b.mentioned() if "nut" in words_of(o)] or b.with_words({"nut"})
    if not nuts:
        raise b.fail("which nut to unscrew")
    nut = nuts[0]
    s = slug(nut)
    plan.add(f"approach_{s}", f"Move the open gripper above the {nut}.")
    plan.add(f"descend_to_{s}", f"Lower the open gripper around the {nut}.")
    for stroke in range(1, UNSCREW_STROKES + 1):
        plan.add(f"grasp_{s}_{stroke}", f"Close the gripper on the {nut}.")
        plan.add(f"turn_{s}_{stroke}", f"Turn the {nut} counter-clockwise, seen from above.")
        if stroke < UNSCREW_STROKES:
            # two subtasks: the fingers are open and off the nut's flats before the wrist
            # turns (still closing on it while turning, they drag the nut back or press it
            # against the bolt)
            plan.add(f"release_{s}_{stroke}", f"Open the gripper to let go of the {nut}.")
            plan.add(f"turn_back_{stroke}", "Turn the open gripper back clockwise.")
    plan.add(f"release_{s}", f"Open the gripper to let go of the {nut}.")
    plan.add("retreat", f"Move the gripper straight up, away from the {nut}.")
    return f"Unscrew the {nut} in {UNSCREW_STROKES} counter-clockwise strokes, regrasping between."


def _pour(b: Binding, plan: Plan) -> str:
    cup = b.moved_object(prefer=is_container)
    target = b.destination(cup)
    c, t = slug(cup), slug(target)
    plan.add(f"approach_{c}_handle", f"Move the open gripper above the {cup}'s handle.")
    plan.add(f"descend_to_{c}_handle", f"Lower the open gripper around the {cup}'s handle.")
    plan.add(f"grasp_{c}_handle", f"Close the gripper on the {cup}'s handle.")
    plan.add(f"lift_{c}", f"Lift the {cup} off the table, keeping it upright.")
    plan.add(f"move_{c}_over_{t}", f"Carry the {cup} over the {target}, keeping it upright.")
    plan.add(
        f"pour_into_{t}", f"Tilt the {cup} slowly so that its contents pour into the {target}."
    )
    plan.add(f"return_{c}_upright", f"Turn the {cup} back upright over the {target}.")
    return f"Hold the {cup} by its handle, tip it over the {target}, then set it upright."


def _fix_typo(b: Binding, plan: Plan) -> str:
    typo = find_typo(b.measure, b.instruction)
    wrong, spare, neighbour = typo.wrong, typo.spare, typo.neighbour
    plan.pick(wrong)
    plan.set_down(
        wrong,
        wrong,
        ("aside", f"Carry {wrong} out of the row, toward the robot, beside {neighbour}."),
        f"Lower {wrong} onto the table next to {neighbour}.",
    )
    plan.pick(spare)
    plan.set_down(
        spare,
        spare,
        (
            "into_row",
            f"Carry {spare} into the row, to the {typo.neighbour_side} of {neighbour}, where "
            "the wrong letter stood.",
        ),
        f"Lower {spare} onto the table beside {neighbour}.",
    )
    return (
        f"The row reads {typo.shown}; replacing {wrong} with the spare {spare} spells {typo.word}."
    )


PLANS: dict[str, Callable[[Binding, Plan], str]] = {
    "place": _place,
    "pick_up": _pick_up,
    "sort": _sort,
    "close_drawer": _close_drawer,
    "press_button": _press_button,
    "erase": _erase,
    "iron": _iron,
    "cut": _cut,
    "sweep": _sweep,
    "unscrew": _unscrew,
    "pour": _pour,
    "fix_typo": _fix_typo,
}
"""Task family → its plan (returns the decomposition's rationale)."""


def decompose(
    instruction: str, observation: Observation, cloud: SceneCloud | None = None
) -> Decomposition:
    """The subtasks of ``instruction`` in the scene of ``observation`` (``cloud``: its
    back-projection, when the caller has it)."""
    measure = SceneMeasure(observation, cloud)
    recognised = recognise(instruction, measure.labels, role="task_decomposer")
    binding = Binding(instruction, recognised.tokens, measure)
    plan = Plan()
    rationale = PLANS[recognised.family.name](binding, plan)
    return Decomposition(
        subtasks=plan.subtasks,
        rationale=f"{recognised.family.name} task: {rationale}",
    )


def task_decomposer(request: CompletionRequest[Any]) -> Decomposition:
    """The heuristic provider callable of the ``task_decomposer`` role."""
    context = request.context
    previous, feedback = context.get("previous"), context.get("feedback")
    if previous is not None and feedback:
        return refine_decomposition(previous, feedback, context["observation"])
    return decompose(context["instruction"], context["observation"], context.get("scene"))
