"""What happened: the executor's ``execution`` and the simulator's ``evaluation``."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from common.schema.base import Model

StepStatus = Literal["converged", "timeout", "aborted", "skipped"]


class StepOutcome(Model):
    """How one program step ended; times are robot time (s), forces N."""

    index: int
    name: str
    status: StepStatus
    duration_s: float
    final_errors: dict[str, float] = Field(
        default_factory=dict, description="controller label → final error (m or rad or N)"
    )
    max_force_n: float = 0.0
    message: str = ""


class Execution(Model):
    """The executor's record of running a program on a robot."""

    kind: Literal["execution"] = "execution"
    status: Literal["completed", "failed", "aborted"]
    robot_id: str
    steps: list[StepOutcome] = Field(default_factory=list)
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    ticks: int = 0
    reason: str = ""


class Evaluation(Model):
    """The task's success predicate, measured from simulator state after an execution."""

    kind: Literal["evaluation"] = "evaluation"
    success: bool
    predicate: str = Field(description="what was checked, in words")
    metrics: dict[str, float] = Field(default_factory=dict)
    message: str = ""
