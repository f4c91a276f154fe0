"""Benchmark of the simulated robot (not collected by pytest): per scene, the real-time factor
of physics + controller in lockstep, and the RGB-D + segmentation render time.

    MUJOCO_GL=egl .venv/bin/python tests/benchmarks/bench_sim_robot.py [scene ...]

The lockstep ``step`` round trip over Zenoh is not measured yet (the bus wiring,
``services/sim_robot/main.py``, is not written).
"""

from __future__ import annotations

import os
import sys
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from common.schema.base import Pose
from common.schema.robot import GripperCommand, ResetRequest, RobotCommand, StepRequest
from services.sim_robot.robot_model import HOME_TCP_POSITION_M, HOME_TCP_ROTATION
from services.sim_robot.scenes import SCENES
from services.sim_robot.sim import SimRobot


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


def main() -> None:
    scenes = sys.argv[1:] or list(SCENES)
    print(f"{'scene':22s} {'RTF (physics+ctrl)':>18s} {'render ms':>10s} {'reset ms':>9s}")
    with SimRobot() as robot:
        for scene in scenes:
            rtf, render_ms, reset_ms = bench(robot, scene)
            print(f"{scene:22s} {rtf:17.1f}x {render_ms:10.1f} {reset_ms:9.1f}")


if __name__ == "__main__":
    main()
