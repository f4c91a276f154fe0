"""Whole-pipeline figures for the heuristic provider, every service a separate process:
submit → program latency, reuse → program latency (a stored skill re-grounded in a new
scene), whole-run wall time against simulated robot time, executor real-time factor.

    .venv/bin/python tests/benchmarks/bench_pipeline.py [--tasks a,b] [--seeds 2000-2002]

Runs ``gta2 bench … --reuse`` on a private deployment and prints its performance section.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--tasks", default="ball_basket,close_drawer,microwave,erase_scribble")
    parser.add_argument("--seeds", default="2000-2002")
    parser.add_argument("--parallel", default="2")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "bench"
        subprocess.run(
            [
                sys.executable,
                "-m",
                "clients.cli.main",
                "bench",
                "--tasks",
                args.tasks,
                "--seeds",
                args.seeds,
                "--parallel",
                args.parallel,
                "--reuse",
                "--out",
                str(out),
            ],
            check=True,
            capture_output=True,
        )
        report = (out / "report.md").read_text()
    performance = report[report.index("## Performance") :]
    table = report[report.index("| task |") : report.index("†")]
    print(f"tasks {args.tasks}, seeds {args.seeds}, {args.parallel} robots in parallel\n")
    print(table)
    print(performance)


if __name__ == "__main__":
    main()
