"""Run benchmark trials through a live deployment over Zenoh, one run per robot at a time.

Each robot gets a thread that takes the next trial, submits it as a normal task (tagged
``bench=<name>``), follows it to its end, optionally refines it with feedback for a number of
rounds, and appends the result to the log. Nothing here calls a service's code directly.
"""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable
from dataclasses import KW_ONLY, dataclass, field
from datetime import datetime
from typing import Any

from clients.bench.attribution import Attribution, attribute
from clients.bench.trials import ResultLog, Round, Trial, TrialResult
from common.contracts.artifact import ArtifactHeader, Feedback, TaskRequest
from common.contracts.errors import Gta2Error
from common.contracts.messages import RunDetail
from common.contracts.outcome import (
    AXIS_ERROR_METRIC,
    KEYPOINT_ERROR_METRIC,
    Evaluation,
    Execution,
)
from common.lib.timing import first_times
from common.runtime.client import Gta2Client

log = logging.getLogger(__name__)

Critic = Callable[[str, Attribution, RunDetail, Gta2Client], Feedback | None]
"""(task, attribution, run detail, client) → the feedback to send, or None to stop refining."""


def _first(detail: RunDetail, stage: str) -> ArtifactHeader | None:
    return next((h for h in detail.artifacts if h.stage == stage), None)


def _latest(detail: RunDetail, stage: str) -> ArtifactHeader | None:
    headers = [h for h in detail.artifacts if h.stage == stage]
    return headers[-1] if headers else None


def critical_path_s(latency: dict[str, float]) -> float:
    """Processing time on the run's critical path: parameters and grounding run side by side."""
    serial = sum(v for stage, v in latency.items() if stage not in ("parameters", "grounding"))
    return serial + max(latency.get("parameters", 0.0), latency.get("grounding", 0.0))


def _seconds(later: datetime, earlier: datetime) -> float:
    return (later - earlier).total_seconds()


@dataclass(eq=False)
class BenchRunner:
    """Runs trials on ``robots`` in parallel and logs each result."""

    client: Gta2Client
    robots: list[str]
    results: ResultLog
    _: KW_ONLY
    bench: str
    refine_rounds: int = 0
    critic: Critic | None = None
    timeout_s: float = 900.0
    on_result: Callable[[TrialResult], None] | None = None
    _lock: threading.Lock = field(default_factory=threading.Lock, init=False)

    def run(
        self,
        trials: list[Trial],
        kind: str = "task",
        skill: Callable[[Trial], str | None] | None = None,
    ) -> list[TrialResult]:
        """Run every trial not in the log yet; returns the new results."""
        done = self.results.load()
        todo: queue.Queue[Trial] = queue.Queue()
        for trial in trials:
            if f"{kind}:{trial.key}" not in done:
                todo.put(trial)
        finished: list[TrialResult] = []

        def work(robot: str) -> None:
            while True:
                try:
                    trial = todo.get_nowait()
                except queue.Empty:
                    return
                result = self.run_trial(trial, robot, kind, skill(trial) if skill else None)
                with self._lock:
                    self.results.append(result)
                    finished.append(result)
                if self.on_result is not None:
                    self.on_result(result)

        threads = [
            threading.Thread(target=work, args=(robot,), name=f"bench:{robot}")
            for robot in self.robots
        ]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        return finished

    # --- one trial ----------------------------------------------------------------------
    def run_trial(
        self, trial: Trial, robot: str, kind: str = "task", skill: str | None = None
    ) -> TrialResult:
        request = TaskRequest(
            instruction=trial.instruction,
            scene=trial.task,
            seed=trial.seed,
            condition=trial.condition,
            robot_id=robot,
            skill=skill,
            perturbation=trial.perturbation,
            regrounding=trial.regrounding,
            tags={
                "bench": self.bench,
                "task": trial.task,
                "kind": kind,
                "seed": str(trial.seed),
                "condition": trial.condition,
                "trial": str(trial.trial),
                **({"perturbation": trial.perturbation} if trial.perturbation else {}),
                **({"regrounding": trial.regrounding} if trial.regrounding else {}),
            },
        )
        run_id = self.client.submit(request)
        detail = self._wait(run_id)
        first, attribution = self._round(0, detail, "")
        rounds = [first]
        for number in range(1, self.refine_rounds + 1):
            if rounds[-1].success or self.critic is None or attribution is None:
                break
            feedback = self.critic(trial.task, attribution, detail, self.client)
            if feedback is None:
                break
            try:
                self.client.feedback(feedback)
            except Gta2Error as exc:
                log.warning("feedback for %s refused: %s", run_id, exc)
                break
            detail = self._wait(run_id, since=detail)
            described = feedback.text or (f"edit {feedback.edit}" if feedback.edit else "retry")
            made, attribution = self._round(number, detail, f"{feedback.stage}: {described}")
            rounds.append(made)
        return self._result(trial, robot, kind, run_id, detail, rounds=rounds)

    def _wait(self, run_id: str, since: RunDetail | None = None) -> RunDetail:
        try:
            return self.client.wait(run_id, timeout_s=self.timeout_s, since=since)
        except TimeoutError:
            log.warning("run %s did not finish in %.0f s", run_id, self.timeout_s)
            return self.client.store.run(run_id)

    def _outcome(self, detail: RunDetail) -> tuple[Execution | None, Evaluation | None]:
        run_id = detail.run.run_id
        execution = evaluation = None
        if _latest(detail, "execution") is not None:
            execution = self.client.store.read(run_id, "execution").content
        evaluation_header = _latest(detail, "evaluation")
        execution_header = _latest(detail, "execution")
        if (
            evaluation_header is not None
            and execution_header is not None
            and evaluation_header.inputs.get("execution") == execution_header.version
        ):
            evaluation = self.client.store.read(run_id, "evaluation").content
        return execution, evaluation

    def _content(self, detail: RunDetail, stage: str) -> Any:
        """The run's latest ``stage`` content, None where it has none."""
        if _latest(detail, stage) is None:
            return None
        return self.client.store.read(detail.run.run_id, stage).content

    def _round(
        self, number: int, detail: RunDetail, feedback: str
    ) -> tuple[Round, Attribution | None]:
        """The round's record, and whom its failure is attributed to (None: a success)."""
        execution, evaluation = self._outcome(detail)
        attribution = attribute(
            detail,
            execution,
            evaluation,
            decomposition=self._content(detail, "decomposition"),
            lifted=self._content(detail, "lifted_skill"),
        )
        success = evaluation is not None and evaluation.success and detail.run.status == "completed"
        versions = {h.stage: h.version for h in detail.artifacts if h.reground is None}
        made = Round(
            round=number,
            success=success,
            status=detail.run.status,
            failure_stage=None if success or attribution is None else attribution.stage,
            failure_reason="" if success or attribution is None else attribution.reason,
            feedback=feedback,
            versions=versions,
        )
        return made, attribution

    def _result(
        self,
        trial: Trial,
        robot: str,
        kind: str,
        run_id: str,
        detail: RunDetail,
        *,
        rounds: list[Round],
    ) -> TrialResult:
        request = _first(detail, "request")
        latency: dict[str, float] = {}
        for header in detail.artifacts:  # the zero-shot chain: first version of each stage
            latency.setdefault(header.stage, header.provenance.latency_s)
        result = TrialResult(
            task=trial.task,
            seed=trial.seed,
            trial=trial.trial,
            instruction=trial.instruction,
            run_id=run_id,
            robot_id=robot,
            rounds=rounds,
            stage_latency_s=latency,
            stage_times_s=first_times(detail.artifacts),
            kind=kind,
            condition=trial.condition,
            perturbation=trial.perturbation,
            regrounding=trial.regrounding,
        )
        program, evaluation = _first(detail, "program"), _first(detail, "evaluation")
        if evaluation is not None:
            evaluated = self.client.store.read(run_id, "evaluation", evaluation.version).content
            result.grounding_error = {
                name: value
                for name, value in evaluated.metrics.items()
                if name.startswith((KEYPOINT_ERROR_METRIC, AXIS_ERROR_METRIC))
            }
        if request is not None and program is not None:
            result.submit_to_program_s = _seconds(program.created_at, request.created_at)
        if request is not None and evaluation is not None:
            result.wall_s = _seconds(evaluation.created_at, request.created_at)
            result.overhead_s = max(0.0, result.wall_s - critical_path_s(latency))
        execution_header = _first(detail, "execution")
        if execution_header is not None:
            execution = self.client.store.read(
                run_id, "execution", execution_header.version
            ).content
            result.sim_time_s = execution.sim_time_s
            result.execution_wall_s = execution.wall_time_s
            produced = [r for r in execution.regroundings if r.program]
            result.regrounding_latency_s = [r.latency_s for r in produced]
            result.regrounding_split_s = [r.split_s for r in produced]
            result.regrounding_errors = [r.error for r in execution.regroundings if r.error]
        return result
