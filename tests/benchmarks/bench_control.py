"""Task-axis control figures: composition tick time for 1–6 controllers, and the executor's
lockstep real-time factor on the simulated robot, in process and over Zenoh.

    MUJOCO_GL=egl .venv/bin/python tests/benchmarks/bench_control.py [--ticks 2000] [--no-sim]

* ``compose``: :func:`common.lib.control.composition.compose` alone, on N objectives.
* ``step tick``: one :meth:`common.lib.control.step.StepRun.tick` with N controllers — every
  controller's objective plus the composition, i.e. the executor's per-tick control cost.
* ``runner``: a force + spiral program (5 N on the table, 4 cm spiral), and the heuristic
  pipeline's program for ``--scene`` (default close_drawer, seed 1000), each run by
  :class:`services.executor.runner.ProgramRunner` on ``SimRobot`` in process, then through
  :class:`common.runtime.robot_client.RemoteRobot` against the ``sim_robot`` service running as a
  separate process behind a private router (lockstep: one ``step`` query per tick). The two
  alternate for ``--rounds`` rounds; each line gives the median, best and worst of its rounds.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from common.contracts.controllers import (
    AxisAlign,
    AxisWaypoint,
    ForceConstant,
    GripperControl,
    PosAlign,
    PosDMPSpiral,
)
from common.contracts.outcome import Execution
from common.contracts.program import Program, ProgramFeature, ProgramStep
from common.contracts.robot import ResetRequest, RobotState, SafetyEnvelope
from common.lib.control.composition import compose
from common.lib.control.features import FeatureState
from common.lib.control.step import StepRun
from common.lib.geometry import arrays_to_pose
from common.runtime.settings import ExecutorSettings, load_settings
from services.compiler.compile import compile_program
from services.executor.runner import ProgramRunner
from services.sim_robot.sim import SimRobot
from tests.services.executor.hybrid import hybrid_program
from tests.support.deployment import remote_robot
from tests.support.heuristic import heuristic_made

SPECS = [
    ForceConstant(axis="-world_z", force=5.0),
    PosDMPSpiral(center="board_surface_center", axis="world_z", radius=0.04),
    AxisAlign(control="eef_z", reference="-world_z"),
    PosAlign(control="eef_tcp", reference="ball_body_center", axis="world_x", offset=0.01),
    AxisWaypoint(control="eef_x", reference="world_x", about="world_z", angles=[0.5, 1.0]),
    GripperControl(state="close", time=0.5),
]
TABLE = {
    "board_surface_center": ProgramFeature(
        definition="board_surface_center", value=(0.5, 0.0, 0.0), object="board"
    ),
    "ball_body_center": ProgramFeature(
        definition="ball_body_center", value=(0.6, 0.1, 0.03), object="ball"
    ),
    **{t: ProgramFeature(definition=t) for t in ("eef_tcp", "eef_x", "eef_z", "world_x")},
    **{t: ProgramFeature(definition=t) for t in ("world_z", "-world_z")},
}


def _state(time_s: float) -> RobotState:
    pose = arrays_to_pose(np.array([0.5, 0.0, 0.01]), np.diag([-1.0, 1.0, -1.0]))
    return RobotState(
        time_s=time_s,
        joint_positions=[0.0] * 6,
        joint_velocities=[0.0] * 6,
        tcp_pose=pose,
        wrench=(0.0, 0.0, 4.0, 0.0, 0.0, 0.0),
        gripper_width_m=0.04,
    )


def bench_ticks(ticks: int) -> None:
    settings = ExecutorSettings()
    for count in range(1, len(SPECS) + 1):
        features = FeatureState(TABLE)
        state = _state(0.0)
        features.update(state.tcp_pose)
        step = ProgramStep(
            name="bench",
            controllers=SPECS[:count],
            duration_s=1e6,
            timeout_s=1e6,
            max_speed_mps=0.25,
        )
        run = StepRun(step, features, settings, SafetyEnvelope(), "open")
        objectives = run.tick(state, 0.0, 0.02).objectives
        compose_times, tick_times = [], []
        for i in range(ticks):
            start = time.perf_counter()
            compose(objectives)
            compose_times.append(time.perf_counter() - start)
            start = time.perf_counter()
            run.tick(state, 0.02 * i, 0.02)
            tick_times.append(time.perf_counter() - start)
        kinds = ", ".join(s.type for s in SPECS[:count])
        print(
            f"{count} controller(s): compose median {statistics.median(compose_times) * 1e6:6.1f}"
            f" µs | step tick median {statistics.median(tick_times) * 1e6:6.1f} µs"
            f" p99 {sorted(tick_times)[int(0.99 * (ticks - 1))] * 1e6:6.1f} µs  ({kinds})"
        )


def _factor(execution: Execution) -> float:
    """Simulated seconds per wall second of one run."""
    return execution.sim_time_s / execution.wall_time_s


def _report(where: str, executions: list[Execution]) -> None:
    factors = sorted(_factor(e) for e in executions)
    last = executions[-1]
    print(
        f"runner {where}: {last.status}, {last.ticks} ticks, sim {last.sim_time_s:.2f} s; "
        f"real-time factor median {statistics.median(factors):5.1f}× "
        f"(best {factors[-1]:.1f}×, worst {factors[0]:.1f}×, {len(factors)} rounds; "
        f"{last.sim_time_s / statistics.median(factors) / last.ticks * 1e3:.2f} ms per tick)"
    )


def heuristic_program(sim: SimRobot, scene: str, seed: int) -> Program:
    """The program the heuristic pipeline makes for ``scene`` (ideal sensing), in process."""
    made = heuristic_made(sim, scene, seed)
    return compile_program(made.skill, made.parameters, made.grounding, load_settings().safety)


def bench_runner(scene: str, seed: int, rounds: int) -> None:
    """The force + spiral program and the heuristic ``scene`` program, each in process and
    over Zenoh, alternating for ``rounds`` rounds (the same seed's world reset before each
    run), so that the machine's drift weighs on both alike."""
    settings = ExecutorSettings()
    with SimRobot() as sim, remote_robot() as remote:
        programs = {
            ("ball_basket", 0, "force + spiral"): hybrid_program(),
            (scene, seed, f"{scene} seed {seed}"): heuristic_program(sim, scene, seed),
        }
        robots = {"in process": sim, "over Zenoh": remote}
        runs: dict[tuple[str, str], list[Execution]] = {}
        for _ in range(rounds):
            for (world, world_seed, name), program in programs.items():
                for where, robot in robots.items():
                    state = robot.reset(ResetRequest(scene=world, seed=world_seed)).robot_state
                    execution = ProgramRunner(robot, settings).run(program, state)
                    runs.setdefault((name, where), []).append(execution)
        for (name, where), executions in runs.items():
            _report(f"{name}, {where}", executions)
        for _world, _seed, name in programs:
            ratio = statistics.median(_factor(e) for e in runs[(name, "over Zenoh")]) / (
                statistics.median(_factor(e) for e in runs[(name, "in process")])
            )
            print(f"{name}: over Zenoh / in process = {ratio:.2f} (medians)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--ticks", type=int, default=2000)
    parser.add_argument("--no-sim", action="store_true", help="only the composition figures")
    parser.add_argument("--scene", default="close_drawer", help="the heuristic program's task")
    parser.add_argument("--seed", type=int, default=1000)
    parser.add_argument("--rounds", type=int, default=5, help="alternating runs per mode")
    args = parser.parse_args()
    bench_ticks(args.ticks)
    if not args.no_sim:
        bench_runner(args.scene, args.seed, args.rounds)


if __name__ == "__main__":
    main()
