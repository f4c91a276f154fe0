"""Benchmark of the simulated robot (not collected by pytest): per scene, the real-time factor
of physics + controller in lockstep (20 ms steps, the arm sweeping at 50 Hz), the RGB-D +
segmentation render time, and the lockstep ``step`` round trip over Zenoh (the robot in its
own process), beside the in-process step of the same command in the same run.

    MUJOCO_GL=egl .venv/bin/python tests/benchmarks/bench_sim_robot.py [scene ...]
    MUJOCO_GL=egl .venv/bin/python tests/benchmarks/bench_sim_robot.py --baseline HEAD [scene ...]

``--baseline REF`` exports ``services/`` and ``common/`` of a git revision to a temporary
directory (``git archive``, read-only on the repository) and measures both trees side by side
in one run: for every scene and round, the working tree and the baseline each run the same
sweep in a fresh subprocess, alternating, and the best of ``--rounds`` is reported (the
machine is shared; the best round is the least disturbed one). ``--physics-only`` skips the
render and bus measurements.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tarfile
import tempfile
import time
from io import BytesIO
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from common.contracts.base import Pose  # noqa: E402
from common.contracts.robot import (  # noqa: E402
    ResetRequest,
    RobotCommand,
    StepRequest,
)
from services.sim_robot.robot_model import HOME_TCP_POSITION_M, HOME_TCP_ROTATION  # noqa: E402
from services.sim_robot.scenes import SCENES  # noqa: E402
from services.sim_robot.sim import SimRobot  # noqa: E402
from tests.support.deployment import remote_robot  # noqa: E402

SIM_SECONDS = 4.0

# The sweep, as a program that runs in any tree with the public SimRobot API (the baseline's
# too): prints {"rtf": ..., "reset_ms": ...} for the scene in argv[1].
SWEEP = """
import json, os, sys, time
os.environ.setdefault("MUJOCO_GL", "egl")
import numpy as np
from common.contracts.base import Pose
from common.contracts.robot import GripperCommand, ResetRequest, RobotCommand, StepRequest
from services.sim_robot.robot_model import HOME_TCP_POSITION_M, HOME_TCP_ROTATION
from services.sim_robot.sim import SimRobot

def pose(p):
    m = np.eye(4); m[:3, :3] = HOME_TCP_ROTATION; m[:3, 3] = p
    return Pose.from_matrix(m)

scene, seconds = sys.argv[1], float(sys.argv[2])
with SimRobot() as robot:
    t0 = time.perf_counter()
    robot.reset(ResetRequest(scene=scene, seed=0))
    reset_ms = (time.perf_counter() - t0) * 1000
    grip = GripperCommand(action="close" if robot.scene.tool else "open")
    steps = round(seconds / 0.02)
    start = time.perf_counter()
    for k in range(steps):
        off = 0.08 * np.array([np.sin(k * 0.05), np.sin(k * 0.03), -0.5 + 0.5 * np.cos(k * 0.04)])
        command = RobotCommand(tcp_target=pose(HOME_TCP_POSITION_M + off), gripper=grip)
        robot.step(StepRequest(command=command, duration_s=0.02))
    rtf = seconds / (time.perf_counter() - start)
print(json.dumps({"rtf": rtf, "reset_ms": reset_ms}))
"""


def _pose(position: np.ndarray) -> Pose:
    matrix = np.eye(4)
    matrix[:3, :3] = HOME_TCP_ROTATION
    matrix[:3, 3] = position
    return Pose.from_matrix(matrix)


def sweep_in(tree: Path, scene: str, sim_seconds: float = SIM_SECONDS) -> dict[str, float]:
    """The sweep of one scene in a fresh interpreter on ``tree``'s code."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    out = subprocess.run(
        [sys.executable, "-c", SWEEP, scene, str(sim_seconds)],
        cwd=tree,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def export_tree(ref: str, into: Path) -> Path:
    """``services/`` and ``common/`` of git revision ``ref`` (plus the package files)."""
    archive = subprocess.run(
        ["git", "archive", ref, "services", "common", "deploy"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    ).stdout
    with tarfile.open(fileobj=BytesIO(archive)) as tar:
        tar.extractall(into, filter="data")
    return into


def render_ms(robot: SimRobot, scene: str) -> float:
    """Mean render time of the fixed camera (RGB + depth + segmentation), ms: the camera
    itself, since ``observe`` renders a still world once."""
    robot.reset(ResetRequest(scene=scene, seed=0))
    robot.observe()  # loads the scene into the renderer
    camera = robot._camera
    start = time.perf_counter()
    for _ in range(5):
        camera.render(robot.data, robot._geom_segment)
    return (time.perf_counter() - start) / 5 * 1000


def bench_bus_step(scene: str = "ball_basket", rounds: int = 300) -> None:
    """Median/p99 of a 20 ms lockstep step over Zenoh vs in process."""
    command = RobotCommand(tcp_target=_pose(HOME_TCP_POSITION_M))
    request = StepRequest(command=command, duration_s=0.02)
    timings = {}
    with remote_robot() as remote, SimRobot("local") as local:
        for name, robot in (("zenoh", remote), ("in-process", local)):
            robot.reset(ResetRequest(scene=scene, seed=0))
            samples = []
            for _ in range(rounds):
                start = time.perf_counter()
                robot.step(request)
                samples.append(time.perf_counter() - start)
            samples.sort()
            timings[name] = (samples[len(samples) // 2], samples[int(0.99 * rounds)])
    (zm, zp), (lm, lp) = timings["zenoh"], timings["in-process"]
    print(
        f"\nlockstep step of 20 ms ({scene}): over Zenoh median {zm * 1e3:.2f} ms p99 "
        f"{zp * 1e3:.2f} ms | in process median {lm * 1e3:.2f} ms p99 {lp * 1e3:.2f} ms | "
        f"bus overhead {(zm - lm) * 1e3:.2f} ms per step"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenes", nargs="*", help="scenes (default: all)")
    parser.add_argument("--baseline", metavar="REF", help="git revision to compare against")
    parser.add_argument("--rounds", type=int, default=2, help="rounds per scene (best kept)")
    parser.add_argument("--physics-only", action="store_true", help="skip render and bus")
    args = parser.parse_args()
    scenes = args.scenes or list(SCENES)
    with tempfile.TemporaryDirectory() as tmp:
        baseline = export_tree(args.baseline, Path(tmp)) if args.baseline else None
        head = f"{'scene':22s} {'RTF (physics+ctrl)':>18s} {'reset ms':>9s}"
        if baseline:
            head += f" {'RTF ' + args.baseline:>14s} {'speed-up':>9s}"
        print(head, flush=True)
        for scene in scenes:
            ours, theirs = [], []
            for _ in range(args.rounds):
                ours.append(sweep_in(ROOT, scene))
                if baseline:
                    theirs.append(sweep_in(baseline, scene))
            best = max(ours, key=lambda r: r["rtf"])
            line = f"{scene:22s} {best['rtf']:17.1f}x {best['reset_ms']:9.0f}"
            if baseline:
                ref = max(r["rtf"] for r in theirs)
                line += f" {ref:13.1f}x {best['rtf'] / ref:8.2f}x"
            print(line, flush=True)
    if args.physics_only:
        return
    print(f"\n{'scene':22s} {'render ms':>10s}")
    with SimRobot() as robot:
        for scene in scenes:
            print(f"{scene:22s} {render_ms(robot, scene):10.1f}", flush=True)
    bench_bus_step()


if __name__ == "__main__":
    main()
