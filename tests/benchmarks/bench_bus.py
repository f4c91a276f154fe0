"""Bus and store figures: request/reply latency through the project's helpers beside raw
zenoh-python in the same run, and store commits per second.

Two payloads: text (an ``Ack`` whose detail is the payload's size in characters) and arrays
(an ``Observation`` whose RGB, depth and segment arrays add up to the size, the bus's large
payload). Raw zenoh sends and echoes as many bytes, and both sides read what they receive.

    MUJOCO_GL=egl .venv/bin/python tests/benchmarks/bench_bus.py [--rounds 2000]

Starts a private router and store (separate processes) on a free loopback port.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import zenoh

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from common.contracts import codec
from common.contracts.artifact import ArtifactCommit, Provenance
from common.contracts.messages import Ack
from common.contracts.observation import Observation
from common.contracts.skill import Decomposition, Subtask
from common.runtime.allocator import keep_large_buffers
from common.runtime.bus import Bus
from common.runtime.store_client import StoreClient
from tests.support import samples
from tests.support.deployment import Deployment, play_robot, wait_alive


def percentiles(values: list[float]) -> tuple[float, float]:
    ordered = sorted(values)
    return statistics.median(ordered), ordered[int(0.99 * (len(ordered) - 1))]


def time_calls(call, rounds: int) -> list[float]:
    for _ in range(min(50, rounds)):
        call()
    out = []
    for _ in range(rounds):
        start = time.perf_counter()
        call()
        out.append(time.perf_counter() - start)
    return out


def time_side_by_side(first, second, rounds: int) -> tuple[list[float], list[float]]:
    """Time two calls in alternation, so that the machine's drift weighs on both alike."""
    for _ in range(min(50, rounds)):
        first()
        second()
    times: tuple[list[float], list[float]] = ([], [])
    for _ in range(rounds):
        for call, out in ((first, times[0]), (second, times[1])):
            start = time.perf_counter()
            call()
            out.append(time.perf_counter() - start)
    return times


def observation_of(size: int) -> Observation:
    """An observation whose arrays (11 bytes per pixel) add up to about ``size`` bytes."""
    pixels = size // 11
    width = 320
    return samples.observation_sample(max(1, pixels // width), width)


def bench_request_reply(server: Bus, client: Bus, size: int, rounds: int, kind: str) -> None:
    message: Ack | Observation = Ack(detail="x" * size) if kind == "text" else observation_of(size)
    schema = type(message)
    helper_key = f"{server.keys.prefix}/bench/helper/{kind}/{size}"
    raw_key = f"{server.keys.prefix}/bench/raw/{kind}/{size}"
    server.serve(helper_key, schema, lambda request, _key: request)
    raw_payload = bytes(len(codec.encode(message)[0]))

    def raw_handler(query: zenoh.Query) -> None:
        query.reply(query.key_expr, query.payload.to_bytes())

    raw_queryable = server.session.declare_queryable(raw_key, raw_handler)
    wait = time.monotonic() + 10
    while time.monotonic() < wait:  # discovery of the two fresh queryables
        try:
            client.request(helper_key, message, schema, timeout_s=0.5)
            if list(client.session.get(raw_key, payload=raw_payload, timeout=0.5)):
                break
        except Exception:
            continue

    def helper_call() -> None:
        client.request(helper_key, message, schema)

    def raw_call() -> None:
        replies = list(client.session.get(raw_key, payload=raw_payload, timeout=5))
        assert replies and replies[0].ok is not None
        assert len(replies[0].ok.payload.to_bytes()) == len(raw_payload)

    helper, raw = time_side_by_side(helper_call, raw_call, rounds)
    raw_queryable.undeclare()
    (hm, hp), (rm, rp) = percentiles(helper), percentiles(raw)
    label = f"{size // 1024} KiB" if size < 1 << 20 else f"{size >> 20} MiB"
    label += f" {kind}"
    print(
        f"request/reply {label:>12}: helpers median {hm * 1e6:8.0f} µs  p99 {hp * 1e6:8.0f} µs"
        f" | raw zenoh median {rm * 1e6:8.0f} µs  p99 {rp * 1e6:8.0f} µs"
        f" | ratio {hm / rm:5.2f}×"
    )


def bench_store(client: StoreClient, commits: int) -> None:
    run_id = client.submit(samples.request())
    client.commit(
        samples.artifact_commit(run_id, "observation", {"request": 1}, samples.observation_sample())
    )
    start = time.perf_counter()
    for i in range(commits):
        client.commit(
            ArtifactCommit(
                run_id=run_id,
                stage="decomposition",
                inputs={"request": 1, "observation": 1},
                feedback_id=f"bench-{i}",
                provenance=Provenance(producer="bench"),
                content=Decomposition(subtasks=[Subtask(name="s", description="d")]),
            )
        )
    elapsed = time.perf_counter() - start
    print(
        f"store commits: {commits / elapsed:7.0f} /s sequential, acknowledged "
        f"({elapsed / commits * 1e3:.2f} ms each, synchronous=FULL, WAL)"
    )
    reads = time_calls(lambda: client.read(run_id, "decomposition"), 300)
    median, p99 = percentiles(reads)
    print(f"store read latest: median {median * 1e6:.0f} µs  p99 {p99 * 1e6:.0f} µs")
    size = len(codec.encode(samples.observation_sample(480, 640))[0])
    print(f"(an Observation 640×480 is {size / 1e6:.1f} MB on the bus)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rounds", type=int, default=2000)
    parser.add_argument("--commits", type=int, default=1000)
    args = parser.parse_args()
    keep_large_buffers()  # as every service process does
    with tempfile.TemporaryDirectory() as tmp:
        deployment = Deployment(data_dir=Path(tmp))
        deployment.start("router")
        deployment.start("store")
        try:
            with deployment.bus("bench-server") as server, deployment.bus("bench") as client:
                wait_alive(client, "store")
                play_robot(client)  # the store admits runs only for an alive robot
                cases = ((1024, "text"), (1 << 20, "text"), (1 << 20, "arrays"))
                for size, kind in cases:
                    rounds = args.rounds if size < 1 << 20 else args.rounds // 10
                    bench_request_reply(server, client, size, rounds, kind)
                bench_store(StoreClient(client), args.commits)
        finally:
            deployment.stop_all()


if __name__ == "__main__":
    main()
