"""Benchmark of the simulated robot (not collected by pytest): per scene, the real-time factor
of physics + controller in lockstep, the RGB-D + segmentation render time, and the lockstep
``step`` round trip over Zenoh (the robot in its own process), beside the in-process step of
the same command in the same run.

    MUJOCO_GL=egl .venv/bin/python tests/benchmarks/bench_sim_robot.py [scene ...]
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from common.robot_client import RemoteRobot
from common.schema.base import Pose
from common.schema.robot import GripperCommand, ResetRequest, RobotCommand, StepRequest
from services.sim_robot.robot_model import HOME_TCP_POSITION_M, HOME_TCP_ROTATION
from services.sim_robot.scenes import SCENES
from services.sim_robot.sim import SimRobot

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from tests.support.deployment import Deployment, wait_alive


def _pose(position: np.ndarray) -> Pose:
    matrix = np.eye(4)
    matrix[:3, :3] = HOME_TCP_ROTATION
    matrix[:3, 3] = position
    return Pose.from_matrix(matrix)


def bench(robot: SimRobot, scene: str, sim_seconds: float = 4.0) -> tuple[float, float, float]:
    """(real-time factor, render ms, reset ms) with the arm sweeping at 50 Hz."""
    t0 = time.perf_counter()
    robot.reset(ResetRequest(scene=scene, seed=0))
    reset_ms = (time.perf_counter() - t0) * 1000
    grip = GripperCommand(action="close" if robot.scene.tool else "open")
    steps = round(sim_seconds / 0.02)
    start = time.perf_counter()
    for k in range(steps):
        offset = 0.08 * np.array(
            [np.sin(k * 0.05), np.sin(k * 0.03), -0.5 + 0.5 * np.cos(k * 0.04)]
        )
        command = RobotCommand(tcp_target=_pose(HOME_TCP_POSITION_M + offset), gripper=grip)
        robot.step(StepRequest(command=command, duration_s=0.02))
    rtf = sim_seconds / (time.perf_counter() - start)
    robot.observe()  # warm the renderer
    start = time.perf_counter()
    for _ in range(5):
        robot.observe()
    render_ms = (time.perf_counter() - start) / 5 * 1000
    return rtf, render_ms, reset_ms


def bench_bus_step(scene: str = "ball_basket", rounds: int = 300) -> None:
    """Median/p99 of a 20 ms lockstep step over Zenoh vs in process."""
    command = RobotCommand(tcp_target=_pose(HOME_TCP_POSITION_M))
    request = StepRequest(command=command, duration_s=0.02)
    with tempfile.TemporaryDirectory() as tmp:
        deployment = Deployment(data_dir=Path(tmp))
        deployment.start("router")
        deployment.start("store")
        deployment.start("sim_robot", "--robot-id", "bench0")
        try:
            with deployment.bus("bench") as bus, SimRobot("local") as local:
                wait_alive(bus, "sim_robot")
                remote = RemoteRobot(bus, "bench0", timeout_s=10)
                timings = {}
                for name, robot in (("zenoh", remote), ("in-process", local)):
                    robot.reset(ResetRequest(scene=scene, seed=0))
                    samples = []
                    for _ in range(rounds):
                        start = time.perf_counter()
                        robot.step(request)
                        samples.append(time.perf_counter() - start)
                    samples.sort()
                    timings[name] = (samples[len(samples) // 2], samples[int(0.99 * rounds)])
        finally:
            deployment.stop_all()
    (zm, zp), (lm, lp) = timings["zenoh"], timings["in-process"]
    print(f"\nlockstep step of 20 ms ({scene}): over Zenoh median {zm * 1e3:.2f} ms p99 "
          f"{zp * 1e3:.2f} ms | in process median {lm * 1e3:.2f} ms p99 {lp * 1e3:.2f} ms | "
          f"bus overhead {(zm - lm) * 1e3:.2f} ms per step")


def main() -> None:
    scenes = sys.argv[1:] or list(SCENES)
    print(f"{'scene':22s} {'RTF (physics+ctrl)':>18s} {'render ms':>10s} {'reset ms':>9s}")
    with SimRobot() as robot:
        for scene in scenes:
            rtf, render_ms, reset_ms = bench(robot, scene)
            print(f"{scene:22s} {rtf:17.1f}x {render_ms:10.1f} {reset_ms:9.1f}")
    bench_bus_step()


if __name__ == "__main__":
    main()
