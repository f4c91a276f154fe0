"""Task success of the heuristic agents in the simulator, per task over seeds (not a test).

For each task and seed: reset the in-process simulator, observe, run the three heuristic
agents on the scene's instruction, ground the skill (the geometric Vision Module, or the
simulator's ground truth with ``--truth``), compile, run with the executor's
``ProgramRunner`` and evaluate. Prints one line per run and a success table.

    MUJOCO_GL=egl .venv/bin/python tests/benchmarks/bench_heuristic_tasks.py \
        --tasks all --seeds 0-9 [--truth] [--instruction 0] [--condition realistic]
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from services.sim_robot.scenes import SCENES
from services.sim_robot.sim import SimRobot
from tests.services.agents.episode import run_one


def _seeds(text: str) -> list[int]:
    if "-" in text:
        low, high = text.split("-")
        return list(range(int(low), int(high) + 1))
    return [int(s) for s in text.split(",")]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--tasks", default="all")
    parser.add_argument("--seeds", default="0-9")
    parser.add_argument("--instruction", type=int, default=0, help="index into the scene's list")
    parser.add_argument("--truth", action="store_true", help="ground from simulator truth")
    parser.add_argument(
        "--condition", default="ideal", choices=("ideal", "realistic"), help="simulator sensing"
    )
    args = parser.parse_args()
    logging.basicConfig(level=logging.ERROR)
    tasks = list(SCENES) if args.tasks == "all" else args.tasks.split(",")
    seeds = _seeds(args.seeds)
    table: dict[str, list[bool]] = {}
    with SimRobot() as robot:
        for task in tasks:
            for seed in seeds:
                try:
                    result = run_one(
                        robot, task, seed, args.instruction, args.truth, args.condition
                    )
                except Exception as exc:  # a failing stage is a failed episode here
                    result = {
                        "success": False,
                        "status": "error",
                        "reason": str(exc)[:160],
                        "sim_s": 0,
                        "wall_s": 0,
                        "agents_s": 0,
                        "metrics": {},
                    }
                table.setdefault(task, []).append(bool(result["success"]))
                print(
                    f"{task:22s} seed {seed}: {'ok  ' if result['success'] else 'FAIL'} "
                    f"{result['status']:9s} sim {result['sim_s']:5.1f} s wall "
                    f"{result['wall_s']:5.1f} s agents {result['agents_s']:.2f} s "
                    f"{result['reason'][:100]}",
                    flush=True,
                )
    print("\ntask                    success")
    rates = []
    for task, results in table.items():
        rate = 100.0 * sum(results) / len(results)
        rates.append(rate)
        print(f"{task:22s} {rate:5.0f} %  ({sum(results)}/{len(results)})")
    print(f"{'average':22s} {sum(rates) / len(rates):5.1f} %")


if __name__ == "__main__":
    main()
