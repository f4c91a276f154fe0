"""Benchmark trials: what to run, and what each run gave (one JSON line per trial).

A trial is (task, seed, trial index). Results go to ``<out>/trials.jsonl`` as they finish;
a re-run of the same benchmark skips trials that already have a result.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import get_args

from common.contracts.perturbations import Perturbation
from common.contracts.robot import RegroundingMode, SensingCondition
from common.contracts.tasks import TASKS, TaskSpec

CONDITIONS: tuple[SensingCondition, ...] = ("realistic", "ideal")
"""The simulator's sensing conditions, in the order the report shows them."""


def _variant(perturbation: str | None, regrounding: str | None) -> str:
    """The part of a trial's key that names its perturbation and re-grounding mode."""
    return (f"+{perturbation}" if perturbation else "") + (f"@{regrounding}" if regrounding else "")


@dataclass(frozen=True)
class Trial:
    """One planned run (``perturbation``: of the suite; ``regrounding``: the run's mode, None
    for the deployment's)."""

    task: str
    seed: int
    trial: int
    instruction: str
    condition: SensingCondition = "realistic"
    perturbation: str | None = None
    regrounding: RegroundingMode | None = None

    @property
    def key(self) -> str:
        variant = _variant(self.perturbation, self.regrounding)
        return f"{self.condition}:{self.task}/{self.seed}/{self.trial}{variant}"


@dataclass
class Round:
    """One attempt of a trial: the zero-shot run or a refinement round."""

    round: int
    success: bool
    status: str
    failure_stage: str | None = None
    failure_reason: str = ""
    feedback: str = ""
    versions: dict[str, int] = field(default_factory=dict)


@dataclass
class TrialResult:
    """Everything the report needs about one trial."""

    task: str
    seed: int
    trial: int
    instruction: str
    run_id: str
    robot_id: str
    rounds: list[Round]
    stage_latency_s: dict[str, float] = field(default_factory=dict)
    stage_times_s: dict[str, dict[str, float]] = field(default_factory=dict)
    """Per stage of the zero-shot chain: waited, read, compute, commit, at (common.lib.timing)."""
    submit_to_program_s: float | None = None
    wall_s: float = 0.0
    sim_time_s: float = 0.0
    execution_wall_s: float = 0.0
    overhead_s: float = 0.0
    kind: str = "task"  # "task" or "reuse"
    condition: SensingCondition = "ideal"  # logs written before conditions existed were ideal
    grounding_error: dict[str, float] = field(default_factory=dict)  # the evaluator's metrics
    perturbation: str | None = None
    regrounding: RegroundingMode | None = None
    regrounding_latency_s: list[float] = field(default_factory=list)
    """Observe → new program of each re-observation point that produced one (s)."""
    regrounding_split_s: list[dict[str, float]] = field(default_factory=list)
    """Where the time of each of those points went: observe, commit, ground, compile (s)."""
    regrounding_errors: list[str] = field(default_factory=list)

    @property
    def key(self) -> str:
        variant = _variant(self.perturbation, self.regrounding)
        return f"{self.kind}:{self.condition}:{self.task}/{self.seed}/{self.trial}{variant}"

    @property
    def column(self) -> str:
        """The report column it counts in: its sensing condition, and its re-grounding mode
        when the benchmark set one."""
        return self.condition + (f" · re-grounding {self.regrounding}" if self.regrounding else "")

    @property
    def zero_shot_success(self) -> bool:
        return bool(self.rounds) and self.rounds[0].success

    def success_within(self, rounds: int) -> bool:
        """Succeeded in the zero-shot run or one of the first ``rounds`` refinements."""
        return any(r.success for r in self.rounds if r.round <= rounds)

    def to_json(self) -> str:
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, line: str) -> TrialResult:
        data = json.loads(line)
        data["rounds"] = [Round(**r) for r in data["rounds"]]
        return cls(**data)


def plan(
    tasks: list[TaskSpec],
    seeds: list[int],
    trials: int,
    conditions: tuple[SensingCondition, ...] = ("realistic",),
    *,
    modes: tuple[RegroundingMode | None, ...] = (None,),
    perturbations: tuple[Perturbation, ...] = (),
) -> list[Trial]:
    """Every (condition, task, seed, trial, mode), task-major so that a partial run covers
    tasks evenly, and the modes of one scene side by side. With ``perturbations``, each of
    them takes the place of the tasks: its scene, disturbed."""
    variants = [(TASKS[p.scene], p.name) for p in perturbations] or [(t, None) for t in tasks]
    return [
        Trial(task.scene, seed, k, task.instruction, condition, perturbation, mode)
        for condition in conditions
        for seed in seeds
        for k in range(trials)
        for task, perturbation in variants
        for mode in modes
    ]


def parse_modes(spec: str | None) -> tuple[RegroundingMode | None, ...]:
    """``None`` → the deployment's mode; ``"off,subtask"`` → those modes side by side."""
    if spec is None:
        return (None,)
    valid = get_args(RegroundingMode)
    wanted = [part.strip() for part in spec.split(",") if part.strip()]
    unknown = [m for m in wanted if m not in valid]
    if unknown or not wanted:
        raise ValueError(
            f"unknown re-grounding mode {', '.join(unknown) or repr(spec)}; choose from "
            + ", ".join(valid)
        )
    return tuple(m for m in valid if m in wanted)  # type: ignore[misc]


def parse_conditions(spec: str) -> tuple[SensingCondition, ...]:
    """``"realistic"``, ``"ideal"``, ``"realistic,ideal"`` or ``"both"`` → conditions, in the
    report's order."""
    wanted = {part.strip() for part in spec.split(",") if part.strip()}
    if "both" in wanted:
        wanted = (wanted - {"both"}) | set(CONDITIONS)
    unknown = sorted(wanted - set(CONDITIONS))
    if unknown or not wanted:
        raise ValueError(
            f"unknown sensing condition {', '.join(unknown) or repr(spec)}; "
            f"choose from {', '.join(CONDITIONS)} or both"
        )
    return tuple(c for c in CONDITIONS if c in wanted)


def parse_seeds(spec: str) -> list[int]:
    """``"100-119"`` or ``"1,5,9"`` or ``"100-104,200"`` → seeds."""
    seeds: list[int] = []
    for raw in spec.split(","):
        part = raw.strip()
        if "-" in part:
            lo, hi = (int(x) for x in part.split("-", 1))
            seeds.extend(range(lo, hi + 1))
        elif part:
            seeds.append(int(part))
    return seeds


class ResultLog:
    """Append-only JSON-lines file of finished trials."""

    def __init__(self, path: Path) -> None:
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)

    def load(self) -> dict[str, TrialResult]:
        if not self.path.exists():
            return {}
        results = {}
        for line in self.path.read_text().splitlines():
            if line.strip():
                result = TrialResult.from_json(line)
                results[result.key] = result
        return results

    def append(self, result: TrialResult) -> None:
        with self.path.open("a") as handle:
            handle.write(result.to_json() + "\n")
