"""Load and soak: many runs submitted at once to several simulated robots of a private
supervised deployment, each run followed to its verdict.

    MUJOCO_GL=egl .venv/bin/python tests/benchmarks/bench_load.py --runs 40 --robots 4
    MUJOCO_GL=egl .venv/bin/python tests/benchmarks/bench_load.py --runs 300 --robots 2 --batch 20

Prints: runs lost (neither completed nor failed with a stored reason), latency from submit to
verdict (p50/p95), whether each robot executed its runs in submission order, the robots'
queues as ``gta2 status`` shows them while the load is on, and per service the resident
memory and open file descriptors at start (after ``--warmup`` runs) and end, and the store's
size per run. ``--batch`` submits that many at a time (a soak); by default all at once.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from clients.bench.deployment import private_deployment
from clients.cli.system import format_queues
from common.contracts.artifact import TaskRequest
from common.contracts.messages import Empty, Health
from common.runtime.bus import Bus
from common.runtime.client import Gta2Client

SCENES = (("ball_basket", "Put the ball into the basket"), ("close_drawer", "Close the drawer"))


def footprint(bus: Bus) -> dict[str, tuple[int, int]]:
    """Service instance → (resident memory in KiB, open file descriptors)."""
    out = {}
    for health in bus.request_all(bus.keys.health_all(), Empty(), Health, timeout_s=10):
        if not isinstance(health, Health):
            continue
        status = Path(f"/proc/{health.pid}/status").read_text()
        rss = int(next(line.split()[1] for line in status.splitlines() if line.startswith("VmRSS")))
        fds = len(list(Path(f"/proc/{health.pid}/fd").iterdir()))
        out[f"{health.service}/{health.instance}"] = (rss, fds)
    return out


def store_bytes(data_dir: Path) -> int:
    return sum(p.stat().st_size for p in data_dir.glob("store.sqlite3*"))


def run_load(client: Gta2Client, runs: int, robots: list[str], batch: int) -> dict:
    submitted: dict[str, tuple[str, float, int]] = {}  # run → (robot, submit time, order)
    verdicts: dict[str, tuple[str, float]] = {}
    lock = threading.Lock()

    def follow(run_id: str) -> None:
        detail = client.wait(run_id, timeout_s=3600)
        with lock:
            verdicts[run_id] = (detail.run.status, time.monotonic())

    followers = []
    for start in range(0, runs, batch):
        for index in range(start, min(runs, start + batch)):
            scene, instruction = SCENES[index % len(SCENES)]
            robot = robots[index % len(robots)]
            request = TaskRequest(instruction=instruction, scene=scene, seed=index, robot_id=robot)
            run_id = client.submit(request)
            submitted[run_id] = (robot, time.monotonic(), index)
            thread = threading.Thread(target=follow, args=(run_id,), daemon=True)
            thread.start()
            followers.append(thread)
        if start == 0:
            print(format_queues(client.store.queues()))
        for thread in followers:
            thread.join()
        followers.clear()
    latencies = sorted(verdicts[r][1] - submitted[r][1] for r in verdicts)
    executed: dict[str, list[tuple[float, int]]] = {}
    for run_id, (robot, _t, order) in submitted.items():
        headers = client.latest(run_id)
        if "execution" in headers:
            started = headers["execution"].created_at.timestamp()
            executed.setdefault(robot, []).append((started, order))
    in_order = {
        robot: [o for _t, o in sorted(pairs)] == sorted(o for _t, o in pairs)
        for robot, pairs in executed.items()
    }
    statuses = [s for s, _t in verdicts.values()]
    return {
        "lost": runs - sum(s in ("completed", "error") for s in statuses),
        "completed": statuses.count("completed"),
        "error": statuses.count("error"),
        "p50": statistics.median(latencies),
        "p95": latencies[int(0.95 * (len(latencies) - 1))],
        "in_order": in_order,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=40)
    parser.add_argument("--robots", type=int, default=4)
    parser.add_argument("--batch", type=int, default=0, help="submit N at a time (0: all)")
    parser.add_argument(
        "--warmup", type=int, default=8, help="runs before the start figures (caches warm up)"
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        data_dir = Path(tmp) / "deployment"
        with (
            private_deployment(data_dir, args.robots, {}) as settings,
            Bus(settings.bus, name="bench-load") as bus,
        ):
            client = Gta2Client(bus)
            run_load(client, args.warmup, settings.robot.ids, args.warmup)
            before = footprint(bus)
            size_before = store_bytes(data_dir)
            started = time.monotonic()
            figures = run_load(client, args.runs, settings.robot.ids, args.batch or args.runs)
            wall = time.monotonic() - started
            after = footprint(bus)
            size_after = store_bytes(data_dir)
    print(
        f"{args.runs} runs on {args.robots} robots in {wall:.0f} s: {figures['completed']} "
        f"completed, {figures['error']} failed with a stored reason, {figures['lost']} lost"
    )
    print(f"submit → verdict: p50 {figures['p50']:.1f} s, p95 {figures['p95']:.1f} s")
    print("executed in submission order per robot:", figures["in_order"])
    print(f"store: {(size_after - size_before) / args.runs / 1024:.0f} KiB per run")
    print(f"{'service':<26} {'RSS start':>10} {'RSS end':>10} {'growth':>7} {'fds':>9}")
    for name, (rss, fds) in sorted(before.items()):
        rss_end, fds_end = after.get(name, (0, 0))
        growth = (rss_end - rss) / rss * 100 if rss else 0.0
        print(
            f"{name:<26} {rss / 1024:8.0f} MB {rss_end / 1024:8.0f} MB {growth:6.1f}% "
            f"{fds:>4}→{fds_end:<4}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
