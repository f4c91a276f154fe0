"""Conformance grid: every conformance skill through every provider SDK, the whole pipeline.

Each (scene, SDK) pair is one run on a private deployment (router, store, robot, grounding,
compiler, executor, and an agents service whose three roles all talk to a local server
speaking that SDK's API, answering with the scene's conformance skill). Prints each run's
result and wall time (and why a run failed), then per role the size of what a provider is
sent and answers, with the tokens that size costs by each provider's published counting
rule (an estimate: the local server does not count tokens).

    MUJOCO_GL=egl .venv/bin/python tests/benchmarks/bench_conformance.py \
        [--scenes all] [--sdks anthropic,openai,gemini] [--seed 3] [--condition ideal]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from services.agents.roles import ROLES
from tests.common.lib.providers.dialects import DIALECTS
from tests.support.scripted_model import (
    CONDITION,
    SEED,
    conformance_scenes,
    conformance_skill,
    finished_run,
    started_cell,
)

CHARS_PER_TOKEN = 4.0
"""Text tokens ≈ characters / 4 (English prose and JSON, all three tokenizers)."""
IMAGE_TOKENS = {"anthropic": 640 * 480 / 750, "openai": 85 + 170 * 4, "gemini": 258}
"""Tokens of one 640×480 image: Anthropic w·h/750; OpenAI high detail, 85 + 170 per 512-px
tile of the image scaled to a 768-px short side (2×2 tiles); Gemini one 768-px tile, 258."""


def text_chars(body: object) -> int:
    """Characters of a recorded request or answer, images (already redacted) excluded."""
    return len(json.dumps(body, ensure_ascii=False))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenes", default="all", help="comma-separated scenes, or all")
    parser.add_argument("--sdks", default=",".join(d.name for d in DIALECTS))
    parser.add_argument("--seed", type=int, default=SEED)
    parser.add_argument("--condition", default=CONDITION, choices=("ideal", "realistic"))
    args = parser.parse_args()
    scenes = conformance_scenes() if args.scenes == "all" else args.scenes.split(",")
    dialects = [d for d in DIALECTS if d.name in args.sdks.split(",")]
    sizes: dict[str, list[tuple[int, int]]] = defaultdict(list)  # role → (in, out) chars
    results = []
    started = time.perf_counter()
    with (
        tempfile.TemporaryDirectory() as data,
        started_cell(Path(data) / "data") as cell,
    ):
        for dialect in dialects:
            for scene in scenes:
                model = cell.serve(dialect)
                model.queue_skill(conformance_skill(scene))
                run_started = time.perf_counter()
                with finished_run(cell, scene, seed=args.seed, condition=args.condition) as (
                    client,
                    run_id,
                    detail,
                ):
                    success, why = False, ""
                    if detail.run.status == "completed":
                        evaluation = client.store.read(run_id, "evaluation").content
                        success, why = evaluation.success, evaluation.summary()
                    elif detail.errors:  # the first: what a repair would have had to mend
                        why = detail.errors[0].summary()
                    for spec in ROLES.values():
                        if any(h.stage == spec.stage for h in detail.artifacts):
                            for call in client.store.read(run_id, spec.stage).provenance.calls:
                                out = text_chars(call.output)
                                sizes[spec.name].append((text_chars(call.request), out))
                wall = time.perf_counter() - run_started
                results.append((scene, dialect.name, success, wall))
                verdict = "SUCCESS" if success else f"FAILURE ({detail.run.status})"
                because = "" if success else f"  {why[:160]}"
                print(
                    f"{scene:22s} {dialect.name:9s} {verdict:18s} {wall:6.1f} s{because}",
                    flush=True,
                )
    total = time.perf_counter() - started
    passed = sum(1 for r in results if r[2])
    print(
        f"\n{passed}/{len(results)} succeeded, {total:.0f} s in all (seed {args.seed}, "
        f"{args.condition})"
    )
    for dialect in dialects:
        mine = [r for r in results if r[1] == dialect.name]
        print(f"  {dialect.name}: {sum(1 for r in mine if r[2])}/{len(mine)}")
    print("\nper role, median over runs: request and answer size, estimated tokens per call")
    print(
        "role              request chars  answer chars  "
        + "  ".join(f"{d.name:>14s}" for d in dialects)
    )
    for role, pairs in sizes.items():
        request = statistics.median(p[0] for p in pairs)
        answer = statistics.median(p[1] for p in pairs)
        estimates = []
        for d in dialects:
            tokens_in = request / CHARS_PER_TOKEN + IMAGE_TOKENS[d.name]
            estimates.append(f"{tokens_in:.0f}+{answer / CHARS_PER_TOKEN:.0f}")
        print(
            f"{role:17s} {request:13.0f} {answer:13.0f}  "
            + "  ".join(f"{e:>14s}" for e in estimates)
        )
    return 0 if passed == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
