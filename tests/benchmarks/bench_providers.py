"""Provider-layer figures: PNG encoding of a camera image, building each role's request, and
the round trip of one completion through the real SDKs against a local fake server (the
provider layer's own overhead: no model time).

    .venv/bin/python tests/benchmarks/bench_providers.py [--rounds 50]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from common.lib.providers.images import encode_png
from services.agents.prompting import AgentInputs, build_request
from tests.common.lib.providers.dialects import DIALECTS
from tests.common.lib.providers.fake_api import FakeApi
from tests.support.samples import decomposition, lifted_skill, observation_sample


def camera_like_image(height: int = 480, width: int = 640) -> np.ndarray:
    """A smooth scene with noise: closer to a render than uniform noise is."""
    rng = np.random.default_rng(0)
    y, x = np.mgrid[0:height, 0:width]
    base = np.stack([x * 255 // width, y * 255 // height, (x + y) * 127 // (width + height)], -1)
    return np.clip(base + rng.integers(-4, 5, base.shape), 0, 255).astype(np.uint8)


def median_ms(call, rounds: int) -> float:
    times = []
    for _ in range(rounds):
        start = time.perf_counter()
        call()
        times.append((time.perf_counter() - start) * 1000)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rounds", type=int, default=50)
    args = parser.parse_args()

    image = camera_like_image()
    png = encode_png(image)
    print(
        f"encode_png 640×480 RGB: {median_ms(lambda: encode_png(image), args.rounds):.1f} ms, "
        f"{len(png) / 1024:.0f} KiB ({len(png) / image.nbytes:.1%} of raw)"
    )

    observation = observation_sample(480, 640)
    observation.rgb[:] = image
    inputs = AgentInputs(
        "Put the ball into the basket", observation, decomposition(), lifted_skill()
    )
    for role in ("task_decomposer", "skill_generator", "parameter_setter"):
        ms = median_ms(lambda role=role: build_request(role, inputs), args.rounds)
        request = build_request(role, inputs)
        print(f"build_request {role}: {ms:.1f} ms, system prompt {len(request.system)} chars")

    request = build_request("skill_generator", inputs)
    answer = lifted_skill().model_dump(mode="json")
    for dialect in DIALECTS:
        os.environ[dialect.key_variable] = "bench"
        with FakeApi(dialect.path) as api:
            api.enqueue(*[dialect.answer(answer, "LiftedSkill")] * (args.rounds + 1))
            with dialect.provider("skill_generator", dialect.settings(api)) as provider:
                provider.complete(request)  # connection set-up
                ms = median_ms(lambda p=provider: p.complete(request), args.rounds)
        print(f"{dialect.name} completion round trip (640×480 image, LiftedSkill): {ms:.1f} ms")


if __name__ == "__main__":
    main()
