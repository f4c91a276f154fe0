"""The benchmark report: every trial as JSON, a Markdown table in the paper's layout, a bar
chart like the paper's Fig. 5 with the paper's real-robot zero-shot figures beside ours, the
failure attribution, and performance figures."""

from __future__ import annotations

import json
import statistics
from collections import Counter
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np

matplotlib.use("Agg")  # files only; never a window
import matplotlib.pyplot as plt

from clients.bench.attribution import CATEGORIES
from clients.bench.trials import CONDITIONS, TrialResult
from common.contracts.outcome import AXIS_ERROR_METRIC, KEYPOINT_ERROR_METRIC
from common.contracts.perturbations import PERTURBATIONS
from common.contracts.tasks import PAPER_AVERAGE_ONE_SUCCESS, PAPER_AVERAGE_ZERO_SHOT, TASKS
from common.lib.timing import median_table, median_times


@dataclass
class TaskRow:
    """Success rates (%) of one task under one sensing condition."""

    task: str
    trials: int
    zero_shot: float
    after_rounds: list[float]
    failures: dict[str, int]
    condition: str = "realistic"
    one_success: float | None = None
    """Under the one-success protocol: the calibrated skill's success over the same seeds
    (0 when its calibration never succeeded); None without the protocol."""


def _pct(hits: int, total: int) -> float:
    return 100.0 * hits / total if total else 0.0


def conditions_of(results: list[TrialResult]) -> list[str]:
    """The report columns present (:attr:`TrialResult.column`: a sensing condition, with
    the re-grounding mode when the benchmark set one), realistic first."""
    present = {r.column: r.condition for r in results}
    return sorted(present, key=lambda column: (CONDITIONS.index(present[column]), column))


def _unperturbed(results: list[TrialResult]) -> list[TrialResult]:
    return [r for r in results if r.perturbation is None]


def task_rows(results: list[TrialResult], rounds: int) -> list[TaskRow]:
    """One row per (condition, task) present: conditions in the report's order, tasks in the
    paper's."""
    rows = []
    results = _unperturbed(results)
    for condition in conditions_of(results):
        for scene in TASKS:
            own = [r for r in results if r.task == scene and r.column == condition]
            trials = [r for r in own if r.kind == "task"]
            if not trials:
                continue
            failures = Counter(r.rounds[0].failure_stage for r in trials if not r.zero_shot_success)
            one_success = None
            if any(r.kind == "calibration" for r in own):
                reused = [r for r in own if r.kind == "one_success"]
                one_success = _pct(sum(r.zero_shot_success for r in reused), len(trials))
            rows.append(
                TaskRow(
                    task=scene,
                    trials=len(trials),
                    zero_shot=_pct(sum(r.zero_shot_success for r in trials), len(trials)),
                    after_rounds=[
                        _pct(sum(r.success_within(k) for r in trials), len(trials))
                        for k in range(1, rounds + 1)
                    ],
                    failures={str(k): v for k, v in failures.items()},
                    condition=condition,
                    one_success=one_success,
                )
            )
    return rows


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def _quantile(values: list[float], q: float) -> float | None:
    if not values:
        return None
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


@dataclass(frozen=True)
class Throughput:
    """Trials finished by one bench invocation on this machine."""

    trials: int
    wall_s: float
    robots: int

    @property
    def per_hour(self) -> float:
        return 3600.0 * self.trials / self.wall_s if self.wall_s > 0 else 0.0


def performance(results: list[TrialResult], throughput: Throughput | None = None) -> dict[str, Any]:
    """Latency and throughput figures over all runs (seconds unless stated); per stage, the
    median split of the zero-shot chains' time (``stage_times_s``)."""
    tasks = [r for r in results if r.kind == "task"]
    reuse = [r for r in results if r.kind == "reuse"]
    program = [r.submit_to_program_s for r in tasks if r.submit_to_program_s is not None]
    reuse_program = [r.submit_to_program_s for r in reuse if r.submit_to_program_s is not None]
    rtf = [r.sim_time_s / r.execution_wall_s for r in results if r.execution_wall_s > 0]
    regrounding = [s for r in results for s in r.regrounding_latency_s]
    splits = [split for r in results for split in r.regrounding_split_s]
    parts = dict.fromkeys(part for split in splits for part in split)
    return {
        "submit_to_program_median_s": _median(program),
        "submit_to_program_p90_s": _quantile(program, 0.9),
        "reuse_to_program_median_s": _median(reuse_program),
        "reuse_to_program_p90_s": _quantile(reuse_program, 0.9),
        "executor_real_time_factor_median": _median(rtf),
        "run_wall_median_s": _median([r.wall_s for r in results if r.wall_s]),
        "bus_store_overhead_median_s": _median([r.overhead_s for r in results if r.wall_s]),
        "sim_time_median_s": _median([r.sim_time_s for r in results if r.sim_time_s]),
        "stage_times_median_s": median_times(r.stage_times_s for r in tasks if r.stage_times_s),
        "regroundings": len(regrounding),
        "regrounding_median_s": _median(regrounding),
        "regrounding_p95_s": _quantile(regrounding, 0.95),
        "regrounding_split_median_s": {
            part: _median([split.get(part, 0.0) for split in splits]) for part in parts
        },
        "throughput": asdict(throughput) | {"per_hour": throughput.per_hour}
        if throughput is not None
        else None,
    }


def grounding_error_rows(results: list[TrialResult]) -> list[dict[str, object]]:
    """Per condition and feature type: count, median and p95 of the evaluator's grounding
    errors over the zero-shot runs (keypoints in mm, axes in degrees); type ``all`` first."""
    rows: list[dict[str, object]] = []
    results = _unperturbed(results)
    for condition in conditions_of(results):
        for prefix, unit, scale in (
            (KEYPOINT_ERROR_METRIC, "mm", 1000.0),
            (AXIS_ERROR_METRIC, "deg", 1.0),
        ):
            by_type: dict[str, list[float]] = {}
            for result in results:
                if result.column != condition or result.kind != "task":
                    continue
                for name, value in result.grounding_error.items():
                    if name.startswith(prefix):
                        kind = name[len(prefix) :].split("/", 1)[0]
                        by_type.setdefault(kind, []).append(scale * value)
            if not by_type:
                continue
            every = [v for values in by_type.values() for v in values]
            for kind, values in [("all", every), *sorted(by_type.items())]:
                rows.append(
                    {
                        "condition": condition,
                        "feature": "keypoint" if prefix == KEYPOINT_ERROR_METRIC else "axis",
                        "type": kind,
                        "unit": unit,
                        "n": len(values),
                        "median": _median(values),
                        "p95": _quantile(values, 0.95),
                    }
                )
    return rows


def _grounding_table(rows: list[dict[str, object]]) -> list[str]:
    if not rows:
        return ["no grounding errors were reported (the evaluator scores simulated runs only)"]
    lines = [
        "| condition | feature | type | n | median | p95 |",
        "|---|---|---|---:|---:|---:|",
    ]
    for row in rows:
        lines.append(
            f"| {row['condition']} | {row['feature']} | {row['type']} | {row['n']} | "
            f"{row['median']:.1f} {row['unit']} | {row['p95']:.1f} {row['unit']} |"
        )
    return lines


def _fmt(value: float | None, unit: str = " s") -> str:
    return "–" if value is None else f"{value:.2f}{unit}"


def _success_table(rows: list[TaskRow], rounds: int) -> list[str]:
    """Tasks down, conditions across (each: trials, zero-shot, after each round), then the
    paper's figures."""
    conditions = list(dict.fromkeys(r.condition for r in rows))
    by_key = {(r.condition, r.task): r for r in rows}
    tasks = [t for t in TASKS if any((c, t) in by_key for c in conditions)]
    prefix = (lambda c: f"{c} ") if len(conditions) > 1 else (lambda c: "")
    protocol = any(r.one_success is not None for r in rows)
    columns = 2 + rounds + protocol
    head = "| task"
    for condition in conditions:
        refine = "".join(
            f" | {prefix(condition)}after {k} round{'s' if k > 1 else ''}"
            for k in range(1, rounds + 1)
        )
        one = f" | gta2 {prefix(condition)}one-success" if protocol else ""
        head += f" | {prefix(condition)}trials | gta2 {prefix(condition)}zero-shot{refine}{one}"
    lines = [
        head + " | paper zero-shot† | paper one-success† |",
        "|---|" + ("---:|" * columns) * len(conditions) + "---:|---:|",
    ]
    for task in tasks:
        spec, cells = TASKS[task], ""
        for condition in conditions:
            row = by_key.get((condition, task))
            if row is None:
                cells += " | –" * columns
                continue
            refine = "".join(f" | {v:.0f}%" for v in row.after_rounds)
            if protocol:
                refine += " | –" if row.one_success is None else f" | {row.one_success:.0f}%"
            cells += f" | {row.trials} | {row.zero_shot:.0f}%{refine}"
        lines.append(
            f"| {spec.title}{cells} | {spec.paper_zero_shot:.0f}% | {spec.paper_one_success:.0f}% |"
        )
    if tasks:
        cells = ""
        for condition in conditions:
            own = [r for r in rows if r.condition == condition]
            refine = "".join(
                f" | {statistics.mean(r.after_rounds[k] for r in own):.1f}%" for k in range(rounds)
            )
            if protocol:
                ones = [r.one_success for r in own if r.one_success is not None]
                refine += f" | **{statistics.mean(ones):.1f}%**" if ones else " | –"
            average = statistics.mean(r.zero_shot for r in own)
            cells += f" | {sum(r.trials for r in own)} | **{average:.1f}%**{refine}"
        paper_zero = statistics.mean(TASKS[t].paper_zero_shot for t in tasks)
        paper_one = statistics.mean(TASKS[t].paper_one_success for t in tasks)
        lines.append(f"| **average**{cells} | {paper_zero:.1f}% | {paper_one:.1f}% |")
    return lines


def _calibration_table(calibrations: list[TrialResult]) -> list[str]:
    """The one-success protocol's calibration runs: when each first succeeded, and the
    feedback it took."""
    lines = [
        "## One-Success calibration (a task's skill is saved after its first success)",
        "",
        "| task | condition | seed | first success | feedback given |",
        "|---|---|---:|---|---|",
    ]
    for result in sorted(calibrations, key=lambda r: (r.column, list(TASKS).index(r.task))):
        first = next((a.round for a in result.rounds if a.success), None)
        if first is None:
            last = result.rounds[-1] if result.rounds else None
            outcome = "never" + (f" ({last.failure_stage}: {last.failure_reason})" if last else "")
        else:
            outcome = (
                "zero-shot" if first == 0 else f"after {first} round{'s' if first > 1 else ''}"
            )
        given = "; ".join(a.feedback for a in result.rounds if a.feedback) or "–"
        lines.append(
            f"| {TASKS[result.task].title} | {result.column} | {result.seed} | {outcome} "
            f"| {given} |"
        )
    return lines


def _category_table(first: str, rows: list[tuple[str, Mapping[str, int]]]) -> list[str]:
    """A Markdown table of failure counts: one row per (name, counts), a column per category."""
    lines = [f"| {first} | " + " | ".join(CATEGORIES) + " |", "|---|" + "---:|" * len(CATEGORIES)]
    for name, counts in rows:
        lines.append(f"| {name} | " + " | ".join(str(counts.get(c, 0)) for c in CATEGORIES) + " |")
    return lines


def _attribution_table(rows: list[TaskRow]) -> list[str]:
    totals: Counter[str] = Counter()
    for row in rows:
        totals.update(row.failures)
    named = [(TASKS[row.task].title, row.failures) for row in rows]
    return _category_table("task", [*named, ("**total**", totals)])


def attribution_by_round(results: list[TrialResult], rounds: int) -> dict[str, list[Counter]]:
    """Per report column, for each round 0..``rounds``: how many trials failed in that round,
    by the stage blamed (the paper's attribution figure). A trial that succeeded earlier
    has no later round and counts in none."""
    tasks = [r for r in _unperturbed(results) if r.kind == "task"]
    found: dict[str, list[Counter]] = {}
    for column in conditions_of(tasks):
        own = [r for r in tasks if r.column == column]
        found[column] = [
            Counter(
                attempt.failure_stage or "infrastructure"
                for r in own
                for attempt in r.rounds
                if attempt.round == k and not attempt.success
            )
            for k in range(rounds + 1)
        ]
    return found


def _round_name(k: int) -> str:
    return "zero-shot" if k == 0 else f"after {k}"


def _attribution_by_round_table(per_round: list[Counter]) -> list[str]:
    return _category_table("round", [(_round_name(k), c) for k, c in enumerate(per_round)])


def attribution_chart(by_round: dict[str, list[Counter]], path: Path, *, title: str) -> None:
    """Stacked bars per round (one group per report column): failures by the stage blamed."""
    columns = list(by_round)
    rounds = len(next(iter(by_round.values())))
    width = 0.8 / len(columns)
    colours = plt.get_cmap("tab10")
    fig, ax = plt.subplots(figsize=(max(6, 1.6 * rounds * len(columns) + 3), 4.5))
    x = np.arange(rounds)
    for i, column in enumerate(columns):
        bottom = np.zeros(rounds)
        for j, category in enumerate(CATEGORIES):
            values = np.array([counts.get(category, 0) for counts in by_round[column]], float)
            if not values.any():
                continue
            ax.bar(
                x + (i - (len(columns) - 1) / 2) * width,
                values,
                width,
                bottom=bottom,
                color=colours(j % 10),
                label=category if i == 0 else None,
                edgecolor="white",
            )
            bottom += values
    ax.set_xticks(x, [_round_name(k) for k in range(rounds)])
    ax.set_ylabel("failed trials")
    ax.set_title(title + (f" ({', '.join(columns)})" if len(columns) > 1 else ""))
    ax.legend(fontsize=8, frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def markdown(
    rows: list[TaskRow],
    results: list[TrialResult],
    rounds: int,
    perf: dict[str, Any],
    *,
    title: str,
    roles: dict[str, str] | None = None,
    by_round: dict[str, list[Counter]] | None = None,
) -> str:
    """The report as Markdown; ``roles``: each agent role's provider, as the runs used it;
    ``by_round``: :func:`attribution_by_round` of the results (with refinement rounds)."""
    conditions = list(dict.fromkeys(r.condition for r in rows)) or conditions_of(results)
    lines = [
        f"# {title}",
        "",
        f"Simulator sensing: {' and '.join(conditions) or '–'} (DESIGN §8; realistic is a "
        "noisy camera with calibration error, D435-class depth, a detector, clutter).",
        "",
    ]
    if roles:
        lines += ["Agents: " + "; ".join(f"{r} {p}" for r, p in roles.items()) + ".", ""]
    if rows:
        lines += [
            *_success_table(rows, rounds),
            "",
            f"† the paper's real-robot results (20 trials per task; averages over all 14 "
            f"tasks {PAPER_AVERAGE_ZERO_SHOT}% zero-shot, {PAPER_AVERAGE_ONE_SUCCESS}% "
            "one-success), shown for reference; ours are simulated.",
            "",
        ]
    calibrations = [r for r in results if r.kind == "calibration"]
    if calibrations:
        lines += [*_calibration_table(calibrations), ""]
    perturbed = perturbation_rows(results)
    if perturbed:
        lines += [*_perturbation_table(perturbed), ""]
    lines += [
        "## Failure attribution (zero-shot failures)",
    ]
    for condition in conditions if rows else []:
        own = [r for r in rows if r.condition == condition]
        lines += [
            "",
            *([f"### {condition}", ""] if len(conditions) > 1 else []),
            *_attribution_table(own),
        ]
    if rounds:
        lines += ["", "## Failure attribution per feedback round (`attribution.png`)"]
        for column, per_round in (by_round or {}).items():
            lines += [
                "",
                *([f"### {column}", ""] if len(conditions) > 1 else []),
                *_attribution_by_round_table(per_round),
            ]
    failed = [r for r in results if r.kind == "task" and not r.zero_shot_success]
    if failed:
        lines += ["", "### Failed trials", ""]
        lines += [
            f"- {r.column} `{r.task}`{f' + {r.perturbation}' if r.perturbation else ''} "
            f"seed {r.seed} (run `{r.run_id}`): "
            f"**{r.rounds[0].failure_stage}** — {r.rounds[0].failure_reason[:300]}"
            for r in failed
        ]
    lines += [
        "",
        "## Grounding error (the evaluator's truth; zero-shot runs)",
        "",
        "Each keypoint and axis the Vision Module measured, against the simulator's truth at "
        "run start (keypoints: distance; axes: angle as lines; "
        "`services/sim_robot/grounding_error.py`).",
        "",
        *_grounding_table(grounding_error_rows(results)),
    ]
    lines += [
        "",
        "## Performance",
        "",
        f"- submit → program: median {_fmt(perf['submit_to_program_median_s'])}, "
        f"p90 {_fmt(perf['submit_to_program_p90_s'])}",
        f"- reuse → program: median {_fmt(perf['reuse_to_program_median_s'])}, "
        f"p90 {_fmt(perf['reuse_to_program_p90_s'])}",
        f"- executor real-time factor (robot time / wall time of the execution): median "
        f"{_fmt(perf['executor_real_time_factor_median'], '×')}",
        f"- whole run wall time: median {_fmt(perf['run_wall_median_s'])} for a median "
        f"{_fmt(perf['sim_time_median_s'])} of robot time",
        f"- bus + store + queueing overhead per run (wall time not spent inside a "
        f"stage): median {_fmt(perf['bus_store_overhead_median_s'])}",
        *_throughput_line(perf["throughput"]),
        *_regrounding_line(perf),
    ]
    if perf["stage_times_median_s"]:
        lines += [
            "",
            "Where the time of a run goes, per stage (median over the zero-shot runs, ms; "
            "waited: from the input's commit to the start, read: the inputs from the store, "
            "commit: to the store's stamp, done at: since submission; `common/lib/timing.py`):",
            "",
            *median_table(perf["stage_times_median_s"]),
        ]
    lines.append("")
    return "\n".join(lines)


def perturbation_rows(results: list[TrialResult]) -> list[dict[str, object]]:
    """Per perturbation and report column: trials, zero-shot success (%), and the
    re-groundings that failed."""
    rows: list[dict[str, object]] = []
    perturbed = [r for r in results if r.perturbation is not None and r.kind == "task"]
    for name in PERTURBATIONS:
        for column in conditions_of(perturbed):
            own = [r for r in perturbed if r.perturbation == name and r.column == column]
            if own:
                rows.append(
                    {
                        "perturbation": name,
                        "task": PERTURBATIONS[name].scene,
                        "column": column,
                        "trials": len(own),
                        "successes": sum(r.zero_shot_success for r in own),
                        "success": _pct(sum(r.zero_shot_success for r in own), len(own)),
                        "regrounding_errors": sum(len(r.regrounding_errors) for r in own),
                    }
                )
    return rows


def _perturbation_table(rows: list[dict[str, object]]) -> list[str]:
    columns = list(dict.fromkeys(str(r["column"]) for r in rows))
    by_key = {(r["perturbation"], r["column"]): r for r in rows}
    lines = [
        "## Perturbation suite (zero-shot success, %)",
        "",
        "A scripted disturbance moves one object mid-run (`common/contracts/perturbations.py`).",
        "",
        "| perturbation | task | " + " | ".join(columns) + " |",
        "|---|---|" + "---:|" * len(columns),
    ]
    for name, spec in PERTURBATIONS.items():
        cells = []
        for column in columns:
            row = by_key.get((name, column))
            cells.append(f"{row['success']:.0f} ({row['trials']})" if row else "–")
        if any(cell != "–" for cell in cells):
            lines.append(f"| {name} | {spec.scene} | " + " | ".join(cells) + " |")
    averages = []
    for column in columns:
        own = [r for r in rows if r["column"] == column]
        trials = sum(int(r["trials"]) for r in own)  # type: ignore[call-overload]
        hits = sum(int(r["successes"]) for r in own)  # type: ignore[call-overload]
        averages.append(f"**{_pct(hits, trials):.1f}** ({trials})")
    lines.append("| **all** | | " + " | ".join(averages) + " |")
    return lines


def _regrounding_line(perf: dict[str, Any]) -> list[str]:
    if not perf.get("regroundings"):
        return []
    return [
        f"- re-grounding while the program runs (observe → new program): "
        f"{perf['regroundings']} points, median {_fmt(perf['regrounding_median_s'])}, "
        f"p95 {_fmt(perf['regrounding_p95_s'])}"
        + "".join(
            f"; {part} {_fmt(seconds)}"
            for part, seconds in perf.get("regrounding_split_median_s", {}).items()
        )
        + (" (medians of each part)" if perf.get("regrounding_split_median_s") else "")
    ]


def _throughput_line(throughput: dict[str, Any] | None) -> list[str]:
    if not throughput:
        return []
    return [
        f"- throughput: {throughput['trials']} trials in {throughput['wall_s']:.0f} s with "
        f"{throughput['robots']} robot(s) on this machine: {throughput['per_hour']:.0f} trials "
        "per hour"
    ]


_CONDITION_COLOURS = {"realistic": ("#2e7d32", "#81c784"), "ideal": ("#1565c0", "#90caf9")}


def chart(rows: list[TaskRow], path: Path, *, title: str) -> None:
    """Grouped bars per task: ours per sensing condition (zero-shot, and the last refinement
    round) beside the paper's real-robot zero-shot figure."""
    tasks = list(dict.fromkeys(r.task for r in rows))
    tasks.sort(key=list(TASKS).index)
    names = [TASKS[t].title for t in tasks]
    x = np.arange(len(tasks))
    series = []
    for condition in dict.fromkeys(r.condition for r in rows):
        by_task = {r.task: r for r in rows if r.condition == condition}
        base = condition.split(" · ")[0]
        zero, after = _CONDITION_COLOURS.get(base, ("#6d4c41", "#bcaaa4"))
        if base != condition and condition.endswith("off"):
            zero, after = after, zero  # the same condition, without re-grounding: paler
        series.append(
            (
                f"gta2 zero-shot, {condition} (sim)",
                [by_task[t].zero_shot if t in by_task else 0.0 for t in tasks],
                zero,
                None,
            )
        )
        if any(r.one_success is not None for r in by_task.values()):
            series.append(
                (
                    f"gta2 one-success, {condition} (sim)",
                    [by_task[t].one_success or 0.0 if t in by_task else 0.0 for t in tasks],
                    after,
                    "..",
                )
            )
        rounds = next(iter(by_task.values())).after_rounds
        if rounds:
            series.append(
                (
                    f"gta2 {condition} after {len(rounds)} feedback round(s) (sim)",
                    [by_task[t].after_rounds[-1] if t in by_task else 0.0 for t in tasks],
                    after,
                    None,
                )
            )
    series.append(
        (
            "paper zero-shot (real robot)",
            [TASKS[t].paper_zero_shot for t in tasks],
            "#9e9e9e",
            "//",
        )
    )
    if any(r.one_success is not None for r in rows):
        series.append(
            (
                "paper one-success (real robot)",
                [TASKS[t].paper_one_success for t in tasks],
                "#616161",
                "xx",
            )
        )
    width = 0.8 / len(series)
    fig, ax = plt.subplots(figsize=(max(8, 0.5 * len(series) * len(tasks) + 3), 4.5))
    for i, (label, values, colour, hatch) in enumerate(series):
        bars = ax.bar(
            x + (i - (len(series) - 1) / 2) * width,
            values,
            width,
            label=label,
            color=colour,
            hatch=hatch,
            edgecolor="white" if hatch is None else "#555",
        )
        for bar, value in zip(bars, values, strict=True):
            ax.text(
                bar.get_x() + bar.get_width() / 2,
                value + 1,
                f"{value:.0f}",
                ha="center",
                va="bottom",
                fontsize=7,
            )
    ax.set_xticks(x, names, rotation=35, ha="right", fontsize=8)
    ax.set_ylim(0, 110)
    ax.set_ylabel("success rate (%)")
    ax.set_title(title)
    ax.legend(
        fontsize=8,
        loc="lower center",
        bbox_to_anchor=(0.5, 1.08),
        ncol=min(len(series), 3),
        frameon=False,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def write_report(
    results: list[TrialResult],
    out: Path,
    *,
    rounds: int,
    title: str,
    throughput: Throughput | None = None,
    roles: dict[str, str] | None = None,
) -> Path:
    """``report.json``, ``report.md``, ``success.png`` and (with refinement rounds)
    ``attribution.png`` in ``out``; returns the Markdown path.
    ``throughput``: what this invocation ran, when it ran any; ``roles``: each agent role's
    provider (see :func:`markdown`)."""
    rows = task_rows(results, rounds)
    perf = performance(results, throughput)
    by_round = attribution_by_round(results, rounds)
    out.mkdir(parents=True, exist_ok=True)
    (out / "report.json").write_text(
        json.dumps(
            {
                "title": title,
                "rounds": rounds,
                "roles": roles or {},
                "tasks": [asdict(r) for r in rows],
                "performance": perf,
                "grounding_error": grounding_error_rows(results),
                "perturbations": perturbation_rows(results),
                "attribution_by_round": {
                    column: [dict(counts) for counts in per_round]
                    for column, per_round in by_round.items()
                },
                "trials": [json.loads(r.to_json()) for r in results],
            },
            indent=2,
            sort_keys=True,
        )
    )
    if rows:
        chart(rows, out / "success.png", title=title)
    if rounds and by_round:
        attribution_chart(by_round, out / "attribution.png", title=title)
    path = out / "report.md"
    path.write_text(
        markdown(rows, results, rounds, perf, title=title, roles=roles, by_round=by_round)
    )
    return path
