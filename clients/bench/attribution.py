"""Which stage is responsible for a failed run, decided from its artifacts.

=====================  =================================================================
stage                  when
=====================  =================================================================
``task_decomposer``    the decomposition failed
``skill_generator``    the lifted skill failed, or the compiler found an unknown feature
``parameter_setter``   the parameters failed, or the compiler rejected a value (unit,
                       missing placeholder, outside the safety envelope)
``vision``             the scene facts or the grounding failed (the Vision Module)
``execution``          the program did not run to its end (a step timed out, the safety
                       envelope stopped it, the robot was lost)
``goal_not_reached``   the program ran cleanly but the task's predicate is false
``infrastructure``     the observation or the evaluation could not be produced
=====================  =================================================================

A clean execution that misses the goal cannot be pinned on one stage from artifacts alone
(the pipeline sees no ground truth); it is reported as its own category.
"""

from __future__ import annotations

from dataclasses import dataclass

from common.contracts.artifact import ErrorRecord
from common.contracts.messages import RunDetail
from common.contracts.outcome import Evaluation, Execution
from common.contracts.stages import STAGE_TABLE, Stage, stage_spec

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


@dataclass(frozen=True)
class Attribution:
    """The responsible stage of a failure and why."""

    stage: str
    reason: str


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
    detail: RunDetail, execution: Execution | None, evaluation: Evaluation | None
) -> Attribution | None:
    """None for a success; otherwise the responsible stage."""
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
    if execution is not None and execution.status != "completed":
        failed = next((s for s in execution.steps if s.status in ("timeout", "aborted")), None)
        where = f"step {failed.index + 1} {failed.name} {failed.status}" if failed else ""
        return Attribution("execution", f"{where}: {execution.reason}".strip(": "))
    if evaluation is not None:
        return Attribution(
            "goal_not_reached",
            f"{evaluation.predicate} is false"
            + (f" ({evaluation.message})" if evaluation.message else ""),
        )
    return Attribution("infrastructure", f"run ended as {detail.run.status} without evaluation")
