"""Benchmark of the sensing conditions (not collected by pytest): per scene, the time per
frame of the ``ideal`` observation (render of RGB + depth + segments) beside the ``realistic``
one (the same render, then the depth, RGB and detector models), split into render and sensor
time, the median over ``--frames`` frames, both conditions measured in one run on one machine.
Then the run-start view: ideal takes one observation; realistic a burst of
``BURST_FRAMES`` observations fused (``perception.burst``); then the agents and the Vision
Module read it as seen (``scene_views.as_seen``: the camera pose levelled to the table, repeated
labels' instances named, letters read from pixels).

    MUJOCO_GL=egl .venv/bin/python tests/benchmarks/bench_sensors.py [--frames 5] [scene ...]

Prints one row per scene (ms per frame) and the median over the scenes.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from common.contracts.robot import ResetRequest  # noqa: E402
from common.lib.perception.burst import BURST_FRAMES, fuse_burst  # noqa: E402
from common.runtime.scene_views import as_seen  # noqa: E402
from services.sim_robot import sensing  # noqa: E402
from services.sim_robot.camera import camera_pose, intrinsics_for  # noqa: E402
from services.sim_robot.scenes import SCENES  # noqa: E402
from services.sim_robot.sim import SimRobot  # noqa: E402


def _ms(start: float) -> float:
    return (time.perf_counter() - start) * 1000.0


def measure(robot: SimRobot, scene: str, condition: str, frames: int) -> tuple[float, float]:
    """(median render ms, median sensor-model ms) per frame of ``scene`` seed 0."""
    robot.reset(ResetRequest(scene=scene, seed=0, condition=condition))
    robot.observe()  # creates the renderer (GL context) outside the timing
    camera, model, data = robot._camera, robot.model, robot.data
    intrinsics = intrinsics_for(model, camera.camera_id, robot.width, robot.height)
    pose = camera_pose(data, camera.camera_id)
    renders, sensors = [], []
    for frame in range(frames):
        start = time.perf_counter()
        rendered = camera.render(data, robot._geom_segment)
        renders.append(_ms(start))
        sensor = robot._sensor
        if sensor is None:
            continue
        start = time.perf_counter()
        sensing.sense(
            sensor.rig,
            frame,
            rendered=rendered,
            cands=sensor.candidates,
            labels=dict(robot._labels),
            intrinsics=intrinsics,
            t_base_camera=pose,
        )
        sensors.append(_ms(start))
    return statistics.median(renders), statistics.median(sensors) if sensors else 0.0


def run_start(robot: SimRobot, scene: str, condition: str) -> tuple[float, float]:
    """(ms for the run-start observation, ms to make it the view the pipeline reads — pose
    levelled to the table, instances named) of ``scene`` seed 0: from
    the reset, as the simulator takes it (the scene loaded into the renderer, rendered once,
    the burst's sensor frames drawn on that render)."""
    robot.reset(ResetRequest(scene=scene, seed=0, condition=condition))
    start = time.perf_counter()
    frames = 1 if condition == "ideal" else BURST_FRAMES
    view = fuse_burst([robot.observe() for _ in range(frames)])
    observed = _ms(start)
    start = time.perf_counter()
    as_seen(view, 0.0)
    return observed, _ms(start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenes", nargs="*", default=sorted(SCENES))
    parser.add_argument("--frames", type=int, default=5)
    args = parser.parse_args()
    header = ("ideal render", "real. render", "sensors", "total")
    print(f"{'scene':22s} {header[0]:>13s} {header[1]:>13s} {header[2]:>9s} {header[3]:>9s}")
    rows = []
    with SimRobot() as robot:
        for scene in args.scenes:
            ideal, _ = measure(robot, scene, "ideal", args.frames)
            render, sensor = measure(robot, scene, "realistic", args.frames)
            rows.append((ideal, render, sensor))
            print(
                f"{scene:22s} {ideal:11.1f}ms {render:11.1f}ms {sensor:7.1f}ms "
                f"{render + sensor:7.1f}ms"
            )
        med = [statistics.median(c) for c in zip(*rows, strict=True)]
        print(
            f"{'median':22s} {med[0]:11.1f}ms {med[1]:11.1f}ms {med[2]:7.1f}ms "
            f"{med[1] + med[2]:7.1f}ms   ({args.frames} frames per scene, seed 0)"
        )
        print(f"\n{'run-start view':22s} {'ideal':>13s} {'realistic':>13s} {'as seen':>9s}")
        views = []
        for scene in args.scenes:
            ideal, _ = run_start(robot, scene, "ideal")
            realistic, naming = run_start(robot, scene, "realistic")
            views.append((ideal, realistic, naming))
            print(f"{scene:22s} {ideal:11.1f}ms {realistic:11.1f}ms {naming:7.1f}ms")
        med = [statistics.median(c) for c in zip(*views, strict=True)]
        print(
            f"{'median':22s} {med[0]:11.1f}ms {med[1]:11.1f}ms {med[2]:7.1f}ms   "
            f"(realistic: a burst of {BURST_FRAMES} frames fused)"
        )


if __name__ == "__main__":
    main()
