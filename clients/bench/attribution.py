"""Which stage is responsible for a failed run, decided from its artifacts and, where the
benchmark's evaluator measured it, from the truth.

=====================  =================================================================
stage                  when
=====================  =================================================================
``task_decomposer``    the decomposition failed
``vision``             the scene facts or the grounding failed, or a grounded feature the
                       program ran on is off the simulator's truth by more than
                       :data:`KEYPOINT_TOLERANCE_M` or :data:`AXIS_TOLERANCE_DEG` (the
                       evaluator's ``keypoint_error_m/…``, ``axis_error_deg/…`` metrics)
``skill_generator``    the lifted skill failed, or the compiler found an unknown feature;
                       or the program ran cleanly on a right grounding, missed the goal,
                       and the skill leaves a subtask without a step or never refers to
                       the object or place a subtask's goal names
``parameter_setter``   the parameters failed, or the compiler rejected a value (unit,
                       missing placeholder, outside the safety envelope); or the program
                       ran cleanly on a right grounding and missed the goal with a skill
                       whose steps cover every subtask and goal (the values decided)
``execution``          the program did not run to its end on a right grounding (a step
                       timed out, the safety envelope stopped it, the robot was lost)
``goal_not_reached``   the program ran cleanly but the task's predicate is false, and the
                       skill is not at hand to judge
``infrastructure``     the observation or the evaluation could not be produced
=====================  =================================================================

Each attribution also says what kind of failure it was (``outcome``: a stage's ``error``,
an ``execution`` that stopped, a ``goal_not_reached``, or ``infrastructure``): the critic
words its feedback by the kind, and sends it where the blame is.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from common.contracts.artifact import ErrorRecord
from common.contracts.messages import RunDetail
from common.contracts.outcome import AXIS_ERROR_METRIC, KEYPOINT_ERROR_METRIC, Evaluation, Execution
from common.contracts.skill import Decomposition, LiftedSkill
from common.contracts.stages import STAGE_TABLE, Stage, stage_spec
from common.lib.perception.words import slug

BLAMED_ROLES: tuple[str, ...] = tuple(s.role for s in STAGE_TABLE if s.is_agent or s.providers)
"""Roles a failure can be pinned on: the stage table's agent and Vision Module roles."""

CATEGORIES = (*BLAMED_ROLES, "execution", "goal_not_reached", "infrastructure")


def stage_owner(stage: Stage) -> str:
    """The category a failure of ``stage`` falls in (the compiler's own failures aside)."""
    spec = stage_spec(stage)
    if spec.role in BLAMED_ROLES:
        return spec.role
    for other in STAGE_TABLE:  # a service's other stages: the scene facts of the Vision Module
        if other.service == spec.service and other.role in BLAMED_ROLES:
            return other.role
    return "execution" if spec.role == "executor" else "infrastructure"


KEYPOINT_TOLERANCE_M = 0.02
"""A grounded keypoint farther than this from its truth (m) is the Vision Module's fault."""
AXIS_TOLERANCE_DEG = 10.0
"""A grounded axis more than this off its truth (degrees, sign-free) is the Vision Module's."""

Outcome = Literal["error", "execution", "goal_not_reached", "infrastructure"]


@dataclass(frozen=True)
class Attribution:
    """The responsible stage of a failure, why, and what kind of failure it was."""

    stage: str
    reason: str
    outcome: Outcome = "error"


def grounding_off(evaluation: Evaluation | None) -> str | None:
    """The grounded feature furthest beyond its tolerance, in words; None when every
    measured one is within (or the evaluator measured none)."""
    if evaluation is None:
        return None
    worst, text = 1.0, None
    for metric, value in evaluation.metrics.items():
        if metric.startswith(KEYPOINT_ERROR_METRIC):
            ratio = value / KEYPOINT_TOLERANCE_M
            what = f"{value * 100:.1f} cm (tolerance {KEYPOINT_TOLERANCE_M * 100:.0f} cm)"
        elif metric.startswith(AXIS_ERROR_METRIC):
            ratio = value / AXIS_TOLERANCE_DEG
            what = f"{value:.1f}° (tolerance {AXIS_TOLERANCE_DEG:.0f}°)"
        else:
            continue
        if ratio > worst:
            worst, text = ratio, f"{metric.split('/')[-1]} grounded {what} off the truth"
    return text


def structure_gap(decomposition: Decomposition, lifted: LiftedSkill) -> str | None:
    """What the skill leaves out of the decomposition: a subtask without a step, or an
    object or place a subtask's goal names that no step refers to; None when it covers all."""
    stepped = {step.subtask for step in lifted.steps}
    missing = [s.name for s in decomposition.subtasks if s.name not in stepped]
    if missing:
        return f"no step for subtask(s) {', '.join(missing)}"
    named = " ".join(str(feature) for feature in lifted.features())
    for subtask in decomposition.subtasks:
        if subtask.goal is None:
            continue
        for label in (subtask.goal.object, subtask.goal.place):
            if slug(label) not in named:
                return f"no step refers to {label!r}, which the goal of {subtask.name} names"
    return None


def _compile_owner(error: ErrorRecord) -> str:
    text = error.reason.lower()
    if error.code == "unsafe" or any(w in text for w in ("placeholder", "unit", "parameter")):
        return "parameter_setter"
    if "ground" in text:
        return "vision"
    return "skill_generator"


def attribute_error(error: ErrorRecord) -> Attribution:
    """The owner of a stage failure."""
    owner = _compile_owner(error) if error.stage == "program" else stage_owner(error.stage)
    return Attribution(owner, f"{error.stage} failed [{error.code}]: {error.reason}")


def attribute(
    detail: RunDetail,
    execution: Execution | None,
    evaluation: Evaluation | None,
    *,
    decomposition: Decomposition | None = None,
    lifted: LiftedSkill | None = None,
) -> Attribution | None:
    """None for a success; otherwise the responsible stage (see the module docstring;
    ``decomposition`` and ``lifted``: the run's latest, to judge a clean miss)."""
    if evaluation is not None and evaluation.success:
        return None
    latest = {h.stage: h for h in detail.artifacts}
    blocking = [
        e
        for e in detail.errors
        if e.stage not in latest or latest[e.stage].created_at < e.created_at
    ]
    if blocking:
        return attribute_error(blocking[-1])
    off = grounding_off(evaluation)
    if execution is not None and execution.status != "completed":
        return _stopped(execution, off)
    if evaluation is not None:
        return _missed(evaluation, off, decomposition, lifted)
    return Attribution(
        "infrastructure",
        f"run ended as {detail.run.status} without evaluation",
        "infrastructure",
    )


def _stopped(execution: Execution, off: str | None) -> Attribution:
    """An execution that did not run to its end: the Vision Module's when the grounding it
    ran on was off, else the execution's."""
    failed = next((s for s in execution.steps if s.status in ("timeout", "aborted")), None)
    where = f"step {failed.index + 1} {failed.name} {failed.status}" if failed else ""
    stopped = f"{where}: {execution.reason}".strip(": ")
    if off is not None:
        return Attribution("vision", f"{off}; {stopped}", "execution")
    return Attribution("execution", stopped, "execution")


def _missed(
    evaluation: Evaluation,
    off: str | None,
    decomposition: Decomposition | None,
    lifted: LiftedSkill | None,
) -> Attribution:
    """A clean execution that missed the goal (see the module docstring's table)."""
    missed = f"{evaluation.predicate} is false" + (
        f" ({evaluation.message})" if evaluation.message else ""
    )
    if off is not None:
        stage, why = "vision", off
    elif decomposition is None or lifted is None:
        return Attribution("goal_not_reached", missed, "goal_not_reached")
    elif (gap := structure_gap(decomposition, lifted)) is not None:
        stage, why = "skill_generator", gap
    else:
        stage, why = "parameter_setter", "the steps cover every subtask on a right grounding"
    return Attribution(stage, f"{why}; {missed}", "goal_not_reached")
