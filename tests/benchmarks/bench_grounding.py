"""Benchmark of the Vision Module (not collected by pytest): grounding latency per observation
and per feature type, and the accuracy of every TASKS.md keypoint/axis against the
simulator's ground truth (read by this script only), on rendered scenes.

    MUJOCO_GL=egl .venv/bin/python tests/benchmarks/bench_grounding.py [--seeds 5 6 7] [scene ...]

Per observation: the whole skill's features on a fresh observation (back-projection
included). Per feature type: one feature alone on a fresh observation, minus the fresh
observation's own cost (reported as "cloud").
"""

from __future__ import annotations

import argparse
import os
import time
from collections import defaultdict

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from common.contracts.controllers import AxisAlign, PosAlign
from common.contracts.errors import GroundingError
from common.contracts.features import is_keypoint, parse_feature
from common.contracts.robot import ResetRequest
from common.contracts.skill import LiftedSkill, LiftedStep
from common.lib.providers.heuristic import HeuristicProvider
from common.runtime.settings import GroundingSettings
from services.grounding.grounder import GeometricLocator, GroundingContext, ground_features
from services.grounding.pointing import heuristic_pointing
from services.grounding.vision import VisionModule
from services.sim_robot.scenes import SCENES
from services.sim_robot.sim import SimRobot


def skill_for(features) -> LiftedSkill:
    """A one-step lifted skill whose controllers read exactly ``features``."""
    controllers = [
        PosAlign(control="eef_tcp", reference=str(f))
        if is_keypoint(f)
        else AxisAlign(control="eef_z", reference=str(f))
        for f in features
    ]
    return LiftedSkill(steps=[LiftedStep(subtask="ground", controllers=controllers)])


def feature_type(name: str) -> str:
    """A coarse kind of feature: ``rim_center``, ``surface_normal``, ``tool end`` …"""
    if "(" in name:
        return name.split("(", maxsplit=1)[0]
    tail = "_".join(name.split("_")[-2:])
    if tail in {"sole_center", "bottom_center", "edge_center", "bristles_bottom"}:
        return "tool end"
    return tail


def timed(function, repeat: int = 3) -> float:
    """Best-of-``repeat`` wall time (s)."""
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def _ms(values: list[float]) -> str:
    return f"mean {np.mean(values) * 1e3:6.1f} ms   max {np.max(values) * 1e3:6.1f} ms"


class Bench:
    """Timings and errors collected over the rendered observations."""

    def __init__(self) -> None:
        self.per_observation: dict[str, list[float]] = defaultdict(list)
        self.per_type: dict[str, list[float]] = defaultdict(list)
        self.cloud_s: list[float] = []
        self.pointing_s: list[float] = []
        self.errors: dict[str, list[float]] = defaultdict(list)
        self.pointing = VisionModule(
            GroundingSettings(backend="vlm"), HeuristicProvider("pointing", heuristic_pointing)
        )

    def measure(self, scene: str, observation, truth: dict[str, np.ndarray]) -> None:
        features = [parse_feature(n) for n in truth]
        result = ground_features(features, GroundingContext(observation), GeometricLocator())
        self.per_observation[scene].append(
            timed(
                lambda: ground_features(features, GroundingContext(observation), GeometricLocator())
            )
        )
        cloud = timed(lambda: GroundingContext(observation))
        self.cloud_s.append(cloud)
        for feature in features:
            elapsed = timed(
                lambda f=feature: ground_features(
                    [f], GroundingContext(observation), GeometricLocator()
                ),
                repeat=2,
            )
            self.per_type[feature_type(str(feature))].append(elapsed - cloud)
            self.errors[f"{scene}: {feature}"].append(error(result.grounding, str(feature), truth))
        skill = skill_for(features)
        self.pointing_s.append(timed(lambda: self.pointing.ground(skill, observation), repeat=2))

    def report(self) -> None:
        print("\nper observation (all TASKS.md features of the scene, fresh observation):")
        for scene, values in self.per_observation.items():
            print(f"  {scene:22s} {_ms(values)}")
        every = [v for values in self.per_observation.values() for v in values]
        print(f"  {'all':22s} {_ms(every)}")
        print(f"  cloud (back-projection) alone: {_ms(self.cloud_s)}")
        print(f"  VLM path, heuristic pointing provider: {_ms(self.pointing_s)}")
        print("\nper feature type (one feature, beyond the cloud):")
        for kind, values in sorted(self.per_type.items(), key=lambda kv: -np.mean(kv[1])):
            print(f"  {kind:18s} {_ms(values)}   (n = {len(values)})")
        print("\naccuracy, max over seeds (cm for keypoints, degrees for axes):")
        for name, values in sorted(self.errors.items()):
            print(f"  {name:60s} {max(values):6.2f}")


def error(grounding, name: str, truth: dict[str, np.ndarray]) -> float:
    """Distance in cm (keypoints) or angle in degrees (axes) to the ground truth."""
    if name in grounding.axes:
        vector = np.array(grounding.axes[name].vector)
        cos = float(vector @ truth[name] / np.linalg.norm(truth[name]))
        return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))
    position = np.array(grounding.keypoints[name].position)
    return float(np.linalg.norm(position - truth[name]) * 100)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("scenes", nargs="*", default=sorted(SCENES))
    parser.add_argument("--seeds", type=int, nargs="+", default=[5, 6, 7])
    args = parser.parse_args()
    bench = Bench()
    with SimRobot() as robot:
        for scene in args.scenes:
            for seed in args.seeds:
                robot.reset(ResetRequest(scene=scene, seed=seed))
                observation = robot.observe()
                truth = robot.scene.ground_truth_keypoints() | robot.scene.ground_truth_axes()
                try:
                    bench.measure(scene, observation, truth)
                except GroundingError as exc:  # report and go on: a benchmark, not a test
                    print(f"{scene} seed {seed}: {exc}")
    bench.report()


if __name__ == "__main__":
    main()
