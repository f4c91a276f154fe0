"""What happened: the executor's ``execution`` and the simulator's ``evaluation``."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from common.contracts.base import Model, NDArray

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


class Trajectory(Model):
    """Decimated executor samples, one row per sample, robot time.

    ``tcp_position`` (N, 3) m and ``tcp_quaternion`` (N, 4) (w, x, y, z), base frame;
    ``force_measured`` / ``force_commanded`` (N, 3) N, base frame (measured: what the
    environment exerts on the tool; commanded: what the robot is asked to push with);
    ``step_index`` (N,) the active program step; ``gripper_width_m`` (N,);
    ``errors``: controller label (``"<step>/<index>:<type>"``) → (N,) error, NaN where the
    controller is not active; ``joint_positions`` (N, J) rad (m for a prismatic joint), the
    arm's joints in the robot's order, when the robot reports them (None in executions
    recorded before they were kept).
    """

    time_s: NDArray
    step_index: NDArray
    tcp_position: NDArray
    tcp_quaternion: NDArray
    force_measured: NDArray
    force_commanded: NDArray
    gripper_width_m: NDArray
    errors: dict[str, NDArray] = Field(default_factory=dict)
    joint_positions: NDArray | None = None


class Regrounding(Model):
    """One re-observation point of an execution: where, what it produced, what moved.

    ``observation``/``grounding``/``program`` are the versions committed there (0: none,
    when it failed); ``moved_m`` maps each keypoint that moved to how far (m, base frame);
    ``latency_s`` is wall time from the observe request to the new program, ``split_s`` its
    parts.
    """

    step: int = Field(ge=0, description="0-based index of the first step it preceded")
    time_s: float = Field(description="robot time of the re-observation (s)")
    observation: int = 0
    grounding: int = 0
    program: int = 0
    latency_s: float = 0.0
    split_s: dict[str, float] = Field(
        default_factory=dict, description="latency by part: observe, commit, ground, compile"
    )
    moved_m: dict[str, float] = Field(default_factory=dict)
    goals_met: list[str] = Field(
        default_factory=list,
        description="remaining subtasks whose goal the re-observation showed holding; those "
        "next in line were skipped",
    )
    error: str = ""


class Execution(Model):
    """The executor's record of running a program on a robot.

    ``trajectory`` holds the decimated samples of the whole run, so that the recording of a
    run can be rebuilt from the store alone; ``regroundings`` the re-observation points
    (``executor.regrounding``), in order.
    """

    kind: Literal["execution"] = "execution"
    status: Literal["completed", "failed", "aborted"]
    robot_id: str
    steps: list[StepOutcome] = Field(default_factory=list)
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    ticks: int = 0
    reason: str = ""
    trajectory: Trajectory | None = None
    regroundings: list[Regrounding] = Field(default_factory=list)

    def summary(self, detail: bool = False) -> str:
        """Status, robot and wall time, every step's status, the reason of a stop;
        ``detail``: every re-grounding too."""
        steps = ", ".join(f"{s.name}:{s.status}" for s in self.steps)
        reason = f"; {self.reason}" if self.reason else ""
        text = (
            f"{self.status} in {self.sim_time_s:.1f} s robot time "
            f"({self.wall_time_s:.1f} s wall); {steps}{reason}"
        )
        if detail:
            text += "".join("\n" + _regrounding_line(r) for r in self.regroundings)
        return text


def _regrounding_line(point: Regrounding) -> str:
    head = f"re-grounded before step {point.step + 1} at {point.time_s:.2f} s"
    if point.error:
        return f"{head}: FAILED {point.error}"
    moved = ", ".join(f"{k} {v * 100:.1f} cm" for k, v in sorted(point.moved_m.items()))
    met = f"; goal already holds: {', '.join(point.goals_met)}" if point.goals_met else ""
    return (
        f"{head}: observation v{point.observation} → grounding v{point.grounding} → "
        f"program v{point.program} in {point.latency_s * 1000:.0f} ms; "
        f"moved: {moved or 'nothing'}{met}"
    )


KEYPOINT_ERROR_METRIC = "keypoint_error_m/"
"""``Evaluation.metrics`` key prefix: ``keypoint_error_m/<type>/<name>`` is a grounded
keypoint's distance to the truth (m), measured by a simulator's evaluator."""

AXIS_ERROR_METRIC = "axis_error_deg/"
"""``Evaluation.metrics`` key prefix: ``axis_error_deg/<type>/<name>`` is a grounded axis's
angle to the truth as lines (degrees)."""


class Evaluation(Model):
    """The task's success predicate, measured from simulator state after an execution."""

    kind: Literal["evaluation"] = "evaluation"
    success: bool
    predicate: str = Field(description="what was checked, in words")
    metrics: dict[str, float] = Field(default_factory=dict)
    message: str = ""

    def summary(self, detail: bool = False) -> str:
        """``SUCCESS|FAILURE: predicate — message``."""
        del detail
        verdict = "SUCCESS" if self.success else "FAILURE"
        return f"{verdict}: {self.predicate}" + (f" — {self.message}" if self.message else "")
