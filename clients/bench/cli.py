"""``gta2 bench``: the task suite through the real services, a report in the paper's layout.

gta2 bench --tasks all --seeds 1000-1019 --parallel 2 --out data/bench/full
gta2 bench --tasks all --seeds 1000-1019 --condition both   # realistic and ideal side by side
gta2 bench --tasks ball_basket,close_drawer --seeds 1000-1001     # a smoke run
gta2 bench --tasks all --seeds 1000-1019 --protocol one-success     # the paper's One-Success
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import time
from collections.abc import Iterator
from pathlib import Path

from tqdm import tqdm

from clients.bench.critic import rule_critic
from clients.bench.deployment import private_deployment, role_overrides
from clients.bench.one_success import calibration_trials, run_protocol
from clients.bench.report import Throughput, write_report
from clients.bench.runner import BenchRunner
from clients.bench.trials import (
    ResultLog,
    Trial,
    TrialResult,
    parse_conditions,
    parse_modes,
    parse_seeds,
    plan,
)
from common.contracts.errors import Gta2Error
from common.contracts.messages import SkillSave
from common.contracts.perturbations import SUITE
from common.contracts.stages import AGENT_STAGES, PROVIDER_ROLES
from common.contracts.tasks import select_tasks
from common.lib.providers.config import role_settings
from common.runtime.bus import Bus
from common.runtime.client import Gta2Client
from common.runtime.settings import REPO_ROOT, Settings, load_settings

log = logging.getLogger(__name__)


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``bench`` on the ``gta2`` command line."""
    bench = sub.add_parser(
        "bench",
        help="run the task suite and write a paper-style report",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    bench.add_argument("--tasks", default="all", help="'all' or comma-separated scene ids")
    bench.add_argument(
        "--seeds",
        default="1000-1019",
        help="seed range, e.g. 1000-1019 or 5,7,9 (tests use seeds below 100)",
    )
    bench.add_argument(
        "--condition",
        default="realistic",
        help="simulator sensing: realistic (default), ideal, or both side by side",
    )
    bench.add_argument("--trials", type=int, default=1, help="runs per task and seed")
    bench.add_argument(
        "--perturb",
        action="store_true",
        help="run the perturbation suite (of the chosen tasks) instead of the tasks: "
        + ", ".join(p.name for p in SUITE),
    )
    bench.add_argument(
        "--regrounding",
        default=None,
        metavar="MODES",
        help="re-grounding modes side by side, e.g. off,subtask (default: the deployment's "
        "executor.regrounding)",
    )
    bench.add_argument(
        "--parallel",
        type=int,
        default=2,
        help="simulated robots run side by side (one process each)",
    )
    bench.add_argument(
        "--refine",
        type=int,
        default=0,
        metavar="ROUNDS",
        help="feedback rounds after a failure (the paper's study: 3)",
    )
    bench.add_argument(
        "--reuse",
        action="store_true",
        help="also re-ground each task's first successful skill on a new seed",
    )
    bench.add_argument(
        "--protocol",
        choices=("zero-shot", "one-success"),
        default="zero-shot",
        help="one-success: per task, refine a run on the calibration seed until it succeeds "
        "(at most 3 rounds), save its skill, re-ground it on every seed (the paper's protocol; "
        "the zero-shot runs of those seeds beside)",
    )
    bench.add_argument(
        "--calibrate",
        type=int,
        metavar="SEED",
        help="the one-success protocol's calibration seed (default: the seed before the "
        "first of --seeds)",
    )
    bench.add_argument(
        "--provider",
        action="append",
        default=[],
        metavar="ROLE=PROVIDER",
        help="|".join(PROVIDER_ROLES) + "=…",
    )
    bench.add_argument("--model", action="append", default=[], metavar="ROLE=MODEL")
    bench.add_argument("--out", type=Path, help="output dir (default data/bench/<name>)")
    bench.add_argument("--name", help="benchmark name (default: from the options)")
    bench.add_argument("--timeout", type=float, default=900.0, help="seconds per run")
    bench.add_argument(
        "--secure",
        action="store_true",
        help="run the private deployment on the secured bus (mutual TLS, access control); "
        "the bench takes part as an operator",
    )
    bench.add_argument(
        "--use-running",
        action="store_true",
        help="use the deployment started by 'gta2 up' instead of a private one",
    )


def _name(args: argparse.Namespace) -> str:
    if args.name:
        return args.name
    tasks = "all" if args.tasks == "all" else args.tasks.replace(",", "+")
    conditions = "+".join(parse_conditions(args.condition))
    variant = ("_perturbed" if args.perturb else "") + (
        f"_reground-{args.regrounding.replace(',', '+')}" if args.regrounding else ""
    )
    if args.protocol == "one-success":
        variant += "_one-success" + (f"-c{args.calibrate}" if args.calibrate is not None else "")
    return f"{tasks}_{conditions}_s{args.seeds}_t{args.trials}_r{args.refine}{variant}"


def _overrides(args: argparse.Namespace) -> dict:
    return role_overrides(args.model, "model", role_overrides(args.provider, "provider"))


def agent_roles(args: argparse.Namespace) -> dict[str, str]:
    """Each language role's provider as the bench's deployment runs it: ``provider (model)``
    and the server's address where one is set (a local server, e.g. a scripted one)."""
    settings = load_settings() if args.use_running else load_settings(**_overrides(args))
    described = {}
    for spec in AGENT_STAGES:
        config = role_settings(settings, spec.role)
        text = config.provider + (f" ({config.model})" if config.model else "")
        described[spec.role] = text + (f" at {config.base_url}" if config.base_url else "")
    return described


@contextlib.contextmanager
def _deployment(args: argparse.Namespace, out: Path) -> Iterator[Settings]:
    if args.use_running:
        yield load_settings()
        return
    overrides = _overrides(args)
    with private_deployment(
        out / "deployment", args.parallel, overrides, secure=args.secure
    ) as settings:
        yield settings


def reuse_skill_name(bench: str, condition: str, task: str) -> str:
    """The name a bench saves a task's first success under: one per bench, condition and
    task (a bench's reuse trials must each re-ground their own task's skill)."""
    return f"{bench}-{condition}-{task}".replace("+", "-")


def _reuse_trials(
    client: Gta2Client, results: list[TrialResult], bench: str, offset: int = 500
) -> list[tuple[Trial, str]]:
    """One reuse trial per task: save its first success as a skill, plan a new seed."""
    planned, seen = [], set()
    for result in results:
        first_of_its_task = (result.condition, result.task) not in seen
        if result.kind != "task" or not first_of_its_task or not result.zero_shot_success:
            continue
        seen.add((result.condition, result.task))
        name = reuse_skill_name(bench, result.condition, result.task)
        with contextlib.suppress(Gta2Error):
            client.store.save_skill(SkillSave(run_id=result.run_id, name=name, overwrite=True))
        trial = Trial(result.task, result.seed + offset, 0, result.instruction, result.condition)
        planned.append((trial, name))
    return planned


def run(args: argparse.Namespace) -> int:
    """Entry of ``gta2 bench``."""
    tasks = select_tasks(args.tasks)
    seeds = parse_seeds(args.seeds)
    try:
        conditions = parse_conditions(args.condition)
        modes = parse_modes(args.regrounding)
    except ValueError as exc:
        print(f"gta2 bench: {exc}")
        return 2
    scenes_chosen = {t.scene for t in tasks}
    perturbations = tuple(p for p in SUITE if p.scene in scenes_chosen) if args.perturb else ()
    if args.perturb and not perturbations:
        print(
            "gta2 bench: no perturbation disturbs the chosen tasks; the suite covers "
            + ", ".join(sorted({p.scene for p in SUITE}))
        )
        return 2
    if args.protocol == "one-success" and args.perturb:
        print("gta2 bench: the one-success protocol runs the tasks; leave out --perturb")
        return 2
    calibrate = args.calibrate if args.calibrate is not None else min(seeds) - 1
    if args.protocol == "one-success" and (calibrate in seeds or calibrate < 0):
        print(
            f"gta2 bench: the calibration seed {calibrate} is "
            + ("one of --seeds" if calibrate in seeds else "negative")
            + "; choose another with --calibrate SEED"
        )
        return 2
    bench = _name(args)
    out = args.out or REPO_ROOT / "data" / "bench" / bench
    results_log = ResultLog(out / "trials.jsonl")
    trials = plan(tasks, seeds, args.trials, conditions, modes=modes, perturbations=perturbations)
    already = results_log.load()
    todo = [t for t in trials if f"task:{t.key}" not in already]
    print(
        f"bench {bench}: {len(trials)} trials ({len(trials) - len(todo)} already done), "
        f"{args.parallel} robot(s), output {out}"
    )
    started = time.monotonic()
    before = len(results_log.load())
    calibration = (
        calibration_trials(tasks, calibrate, conditions) if args.protocol == "one-success" else []
    )
    if todo or args.reuse or calibration:
        _run_trials(
            args, out, bench, trials, todo=todo, results_log=results_log, calibration=calibration
        )
    finished = len(results_log.load()) - before
    throughput = (
        Throughput(trials=finished, wall_s=time.monotonic() - started, robots=args.parallel)
        if finished
        else None
    )
    scenes = {t.scene for t in tasks}
    planned = {f"task:{t.key}" for t in trials}
    results = [
        r
        for key, r in results_log.load().items()
        if r.task in scenes and r.condition in conditions and (key in planned or r.kind != "task")
    ]
    report = write_report(
        results,
        out,
        rounds=args.refine,
        title=f"gta2 benchmark — {bench}",
        throughput=throughput,
        roles=agent_roles(args),
    )
    print(report.read_text())
    print(
        f"\nreport: {report}  chart: {out / 'success.png'}  trials: {results_log.path}  "
        f"({time.monotonic() - started:.0f} s)"
    )
    return 0


def _run_trials(
    args: argparse.Namespace,
    out: Path,
    bench: str,
    trials: list[Trial],
    *,
    todo: list[Trial],
    results_log: ResultLog,
    calibration: list[Trial],
) -> None:
    with _deployment(args, out) as settings, Bus(settings.bus, name="bench") as bus:
        client = Gta2Client(bus)
        robots = settings.robot.ids[: args.parallel]
        with tqdm(total=len(todo), unit="run", dynamic_ncols=True) as bar:

            def progress(result: TrialResult) -> None:
                bar.set_postfix_str(
                    f"{result.condition} {result.task} seed {result.seed}: "
                    f"{'ok' if result.zero_shot_success else 'FAIL'}"
                )
                bar.update(1)

            runner = BenchRunner(
                client,
                robots,
                results_log,
                bench=bench,
                refine_rounds=args.refine,
                critic=rule_critic,
                timeout_s=args.timeout,
                on_result=progress,
            )
            runner.run(trials)
            if calibration:
                bar.total += len(calibration) + len(trials)
                planned = run_protocol(
                    runner,
                    client,
                    results_log,
                    evaluation=trials,
                    calibration=calibration,
                    bench=bench,
                )
                bar.total -= len(calibration) + len(trials) - planned
            if args.reuse:
                reuse = _reuse_trials(client, list(results_log.load().values()), bench)
                skills = {trial.key: name for trial, name in reuse}
                bar.total += len(reuse)
                runner.refine_rounds = 0
                runner.run([t for t, _ in reuse], kind="reuse", skill=lambda t: skills[t.key])
