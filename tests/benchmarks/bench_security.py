"""What securing the bus costs: request/reply (a store read) and a lockstep robot step, on
plain TCP (peers, as a single host runs by default), mutual TLS, and mutual TLS with access
control (both with every session a client of its router), measured side by side in one run.

    MUJOCO_GL=egl .venv/bin/python tests/benchmarks/bench_security.py [--rounds 1000]

Each mode gets a private router, store and simulated robot (separate processes) on a free
loopback port; the client presents the executor's certificate (the one identity that may
step a robot).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from common.contracts.manifest import ServiceManifest
from common.contracts.messages import ArtifactQuery, ArtifactReply
from common.contracts.robot import ResetReply, ResetRequest, RobotState, StepRequest
from common.runtime.acl import service_manifests
from common.runtime.allocator import keep_large_buffers
from common.runtime.bus import Bus
from common.runtime.certs import make_certificates
from common.runtime.store_client import StoreClient
from tests.support import samples
from tests.support.deployment import Deployment, wait_alive

MODES = ("off", "tls", "tls+acl")


def _executor() -> ServiceManifest:
    return next(m for m in service_manifests() if m.service == "executor")


def _median_us(samples_s: list[float]) -> float:
    return statistics.median(samples_s) * 1e6


def measure(mode: str, rounds: int, root: Path) -> tuple[float, float]:
    """(store read, lockstep step) medians in µs for one security mode."""
    deployment = Deployment(data_dir=root / mode.replace("+", "-"))
    if mode != "off":
        certs = root / "certs"
        deployment.extra_env |= {
            "GTA2_BUS__SECURITY__MODE": mode,
            "GTA2_BUS__SECURITY__CERTS_DIR": str(certs),
        }
    for service in ("router", "store"):
        deployment.start(service)
    deployment.start("sim_robot", "--robot-id", "sim0")
    try:
        settings = deployment.settings().bus
        with Bus(settings, name="operator") as operator:
            wait_alive(operator, "store", timeout_s=60)
            wait_alive(operator, "sim_robot", timeout_s=120)
            run_id = StoreClient(operator).submit(samples.request())
        with Bus(settings, name="executor", manifest=_executor()) as bus:
            query = ArtifactQuery(run_id=run_id, stage="request", version=1)
            key = bus.keys.store("read")
            reads = []
            for _ in range(rounds):
                start = time.perf_counter()
                bus.request(key, query, ArtifactReply)
                reads.append(time.perf_counter() - start)
            reset = ResetRequest(scene="ball_basket", seed=0)
            bus.request(bus.keys.robot("sim0", "reset"), reset, ResetReply, timeout_s=60)
            step = StepRequest(command=samples.all_samples()["RobotCommand"], duration_s=0.02)
            steps = []
            for _ in range(rounds):
                start = time.perf_counter()
                bus.request(bus.keys.robot("sim0", "step"), step, RobotState)
                steps.append(time.perf_counter() - start)
        return _median_us(reads), _median_us(steps)
    finally:
        deployment.stop_all()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rounds", type=int, default=1000)
    args = parser.parse_args()
    keep_large_buffers()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        make_certificates(root / "certs", ["router", "store", "sim_robot", "executor", "operator"])
        figures = {mode: measure(mode, args.rounds, root) for mode in MODES}
    read_off, step_off = figures["off"]
    for mode, (read, step) in figures.items():
        print(
            f"{mode:>8}: store read median {read:7.0f} µs ({read / read_off:4.2f}× plain)"
            f" | lockstep step median {step:7.0f} µs ({step / step_off:4.2f}× plain)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
