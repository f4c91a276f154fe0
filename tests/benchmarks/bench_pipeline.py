"""Whole-pipeline figures for the heuristic provider, every service a separate process:
submit → program latency, reuse → program latency (a stored skill re-grounded in a new
scene), where each stage's time goes, executor real-time factor and trials per hour.

    .venv/bin/python tests/benchmarks/bench_pipeline.py [--tasks a,b] [--seeds 2000-2002]
        [--condition ideal|realistic] [--parallel 1] [--baseline REV]

Runs ``gta2 bench … --reuse`` on a private deployment and prints its performance section.
``--baseline REV`` checks the revision out in a temporary git worktree and runs the same
bench there first, on the same machine in the same run, then prints both sections and the
ratios of their medians (the worktree uses this checkout's virtual environment).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FIGURES = (
    ("submit_to_program_median_s", "submit → program median"),
    ("reuse_to_program_median_s", "reuse → program median"),
    ("run_wall_median_s", "whole run wall time median"),
)


def run_bench(tree: Path, args: argparse.Namespace, out: Path) -> tuple[dict, str]:
    """(figures, report.md's performance section) of one bench in ``tree``: report.json's
    performance, the trials per hour of the whole command (start-up included, measured the
    same way in both trees) and each trial's zero-shot verdict."""
    command = [
        sys.executable,
        "-m",
        "clients.cli.main",
        "bench",
        "--tasks",
        args.tasks,
        "--seeds",
        args.seeds,
        "--condition",
        args.condition,
        "--parallel",
        args.parallel,
        "--reuse",
        "--out",
        str(out),
    ]
    started = time.monotonic()
    subprocess.run(command, check=True, capture_output=True, cwd=tree)
    wall_s = time.monotonic() - started
    report = (out / "report.md").read_text()
    figures = json.loads((out / "report.json").read_text())
    trials = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]
    performance = figures["performance"] | {
        "command_trials_per_hour": 3600.0 * len(trials) / wall_s,
        "verdicts": {
            f"{t['kind']}:{t['task']}/{t['seed']}": bool(t["rounds"] and t["rounds"][0]["success"])
            for t in trials
        },
    }
    return performance, report[report.index("## Performance") :]


def _verdict(success: bool) -> str:
    return "success" if success else "failure"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tasks", default="ball_basket,close_drawer,microwave,erase_scribble")
    parser.add_argument("--seeds", default="2000-2002")
    parser.add_argument("--condition", default="realistic", choices=("ideal", "realistic"))
    parser.add_argument("--parallel", default="2")
    parser.add_argument("--baseline", metavar="REV", help="git revision to measure beside")
    args = parser.parse_args()
    print(
        f"tasks {args.tasks}, seeds {args.seeds}, {args.condition} sensing, "
        f"{args.parallel} robot(s) in parallel\n"
    )
    with tempfile.TemporaryDirectory() as tmp:
        figures = {}
        if args.baseline:
            tree = Path(tmp) / "baseline"
            subprocess.run(
                ["git", "worktree", "add", "--detach", str(tree), args.baseline],
                check=True,
                capture_output=True,
                cwd=ROOT,
            )
            try:
                figures["baseline"], section = run_bench(tree, args, Path(tmp) / "bench-base")
            finally:
                subprocess.run(
                    ["git", "worktree", "remove", "--force", str(tree)], check=True, cwd=ROOT
                )
            print(f"### baseline {args.baseline}\n\n{section}")
        figures["this tree"], section = run_bench(ROOT, args, Path(tmp) / "bench")
        print(f"### this tree\n\n{section}")
    if "baseline" in figures:
        print("### ratios (baseline / this tree)\n")
        for key, label in FIGURES:
            base, ours = figures["baseline"].get(key), figures["this tree"].get(key)
            if base and ours:
                print(f"- {label}: {base:.3f} s → {ours:.3f} s ({base / ours:.2f}× faster)")
        base_rate = figures["baseline"]["command_trials_per_hour"]
        our_rate = figures["this tree"]["command_trials_per_hour"]
        print(
            f"- trials per hour (the whole bench command): {base_rate:.0f} → {our_rate:.0f} "
            f"({our_rate / base_rate:.2f}×)"
        )
        base, ours = figures["baseline"]["verdicts"], figures["this tree"]["verdicts"]
        differ = sorted(k for k in base.keys() & ours.keys() if base[k] != ours[k])
        print(
            f"- verdicts: {len(base.keys() & ours.keys()) - len(differ)} of "
            f"{len(base.keys() & ours.keys())} identical"
            + (
                "; different (baseline → this tree): "
                + ", ".join(f"{k} {_verdict(base[k])} → {_verdict(ours[k])}" for k in differ)
                if differ
                else ""
            )
        )


if __name__ == "__main__":
    main()
