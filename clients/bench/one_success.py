"""The paper's One-Success protocol (``gta2 bench --protocol one-success``).

Per task and sensing condition: a *calibration* run on a seed of its own, refined with the
critic's feedback until its first success (at most :data:`CALIBRATION_ROUNDS` rounds); the
skill it ends with is saved and re-grounded on every evaluation seed (*one_success* trials,
no feedback). A task whose calibration never succeeded has no skill: its evaluation seeds
count as failures (the report says so). The zero-shot trials of the same evaluation seeds
run beside, so the report sets both columns beside the paper's.

The skill saved is the run's lifted skill as refined; refinements given to the Parameter
Setter or the Vision Module are not part of a saved skill, so they do not carry over.
"""

from __future__ import annotations

import contextlib

from clients.bench.runner import BenchRunner
from clients.bench.trials import ResultLog, Trial, TrialResult
from common.contracts.errors import Gta2Error
from common.contracts.messages import SkillSave
from common.contracts.robot import SensingCondition
from common.contracts.tasks import TaskSpec
from common.runtime.client import Gta2Client

CALIBRATION_ROUNDS = 3
"""Feedback rounds a calibration run may take to its first success (the paper's protocol)."""


def skill_name(bench: str, condition: str, task: str) -> str:
    """The name a task's calibrated skill is saved under (one per bench, condition, task)."""
    return f"{bench}-one-success-{condition}-{task}".replace("+", "-")


def calibration_trials(
    tasks: list[TaskSpec], seed: int, conditions: tuple[SensingCondition, ...]
) -> list[Trial]:
    """One calibration trial per condition and task, on ``seed``."""
    return [
        Trial(task.scene, seed, 0, task.instruction, condition)
        for condition in conditions
        for task in tasks
    ]


def save_calibrated(
    client: Gta2Client, results: list[TrialResult], bench: str
) -> dict[tuple[str, str], str]:
    """(condition, task) → the name of its saved skill, for each calibration that succeeded
    within its rounds."""
    saved: dict[tuple[str, str], str] = {}
    for result in results:
        if result.kind != "calibration" or not result.success_within(CALIBRATION_ROUNDS):
            continue
        name = skill_name(bench, result.condition, result.task)
        with contextlib.suppress(Gta2Error):  # already saved by an earlier, resumed run
            client.store.save_skill(SkillSave(run_id=result.run_id, name=name, overwrite=True))
        saved[(result.condition, result.task)] = name
    return saved


def run_protocol(
    runner: BenchRunner,
    client: Gta2Client,
    log: ResultLog,
    *,
    evaluation: list[Trial],
    calibration: list[Trial],
    bench: str,
) -> int:
    """Calibrate, save, then run every evaluation trial of a calibrated task on its skill;
    returns the number of trials planned (calibrations and evaluations)."""
    rounds = runner.refine_rounds
    try:
        runner.refine_rounds = CALIBRATION_ROUNDS
        runner.run(calibration, kind="calibration")
        skills = save_calibrated(client, list(log.load().values()), bench)
        calibrated = [t for t in evaluation if (t.condition, t.task) in skills]
        runner.refine_rounds = 0  # a calibrated skill is judged as it is
        runner.run(calibrated, kind="one_success", skill=lambda t: skills[(t.condition, t.task)])
    finally:
        runner.refine_rounds = rounds
    return len(calibration) + len(calibrated)
