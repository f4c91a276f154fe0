"""Mutated payloads of every schema to every queryable of the services that serve any, over
raw Zenoh as a third-party client would send them: every answer is a success or a named
error (never ``internal``, never silence), and no service restarts."""

from __future__ import annotations

import random
from collections import Counter

import pytest
import zenoh

from common.contracts import codec
from common.contracts.errors import ERROR_TYPES
from common.contracts.manifest import with_common_keys
from common.contracts.messages import ErrorReply, Health
from common.contracts.registry import MODELS
from common.runtime.service import load_manifest
from common.runtime.settings import REPO_ROOT
from tests.support import samples
from tests.support.deployment import play_robot, wait_alive
from tests.support.fuzz import mutations

pytestmark = pytest.mark.slow

SERVICES = ("store", "sim_robot", "compiler", "grounding")
"""The services that serve queryables beyond health (agents, executor and viz serve only
health, which the same loop fuzzes for these four)."""

PER_KEY = 160
"""Mutated payloads per queryable (18 queryables: about 2,900 payloads)."""

NAMED_CODES = set(ERROR_TYPES) - {"error"}
"""Error codes that name what went wrong (``internal`` is a bug, ``error`` says nothing)."""


def _queryables(keys) -> list[tuple[str, str, str, str]]:
    """(service, key, payload schema, reply schema) for every served key."""
    found = []
    for service in SERVICES:
        manifest = with_common_keys(
            load_manifest(REPO_ROOT / "services" / service / "manifest.toml")
        )
        for decl in manifest.serves:
            key = keys.expand(decl.key.replace("*", "{run_id}"), service=service, robot_id="sim0")
            found.append((service, key.replace("*", "fuzz-run"), decl.payload[0], decl.reply[0]))
    return found


def test_every_queryable_answers_mutated_payloads_with_a_result_or_a_named_error(deployment):
    processes = {
        s: deployment.start(s, *(("--robot-id", "sim0") if s == "sim_robot" else ()))
        for s in SERVICES
    }
    rng = random.Random(20261224)
    schemas = sorted(MODELS)
    valid = samples.all_samples()
    outcomes: Counter[str] = Counter()
    with deployment.bus("fuzz") as bus:
        for service in SERVICES:
            wait_alive(bus, service, timeout_s=120)
        play_robot(bus, "sim1")  # a second robot, so that requests for it are admitted too
        pids = {h.service: h.pid for h in _healths(bus)}
        assert set(pids) == set(SERVICES)
        session = bus.session
        for service, key, payload_schema, reply_schema in _queryables(bus.keys):
            for payload in mutations(valid[payload_schema], PER_KEY, rng, schemas):
                replies = list(
                    session.get(
                        key,
                        payload=payload.data,
                        encoding=zenoh.Encoding(payload.encoding),
                        timeout=30,
                    )
                )
                where = f"{service} {key} ({payload.how})"
                assert len(replies) == 1, f"{len(replies)} answers from {where}"
                reply = replies[0]
                if reply.ok is not None:
                    codec.decode(
                        reply.ok.payload.to_bytes(), str(reply.ok.encoding), MODELS[reply_schema]
                    )
                    outcomes["ok"] += 1
                    continue
                error = codec.decode(
                    reply.err.payload.to_bytes(), str(reply.err.encoding), ErrorReply
                )
                assert error.code in NAMED_CODES, f"{where}: [{error.code}] {error.message}"
                assert error.message, where
                outcomes[error.code] += 1
        assert {h.service: h.pid for h in _healths(bus)} == pids  # nobody restarted
    assert all(p.alive() for p in processes.values())
    assert sum(outcomes.values()) >= 2500, outcomes
    assert outcomes["schema"] > 0 and outcomes["ok"] > 0, outcomes  # both sides were reached


def _healths(bus) -> list[Health]:
    return [
        h
        for service in SERVICES
        for h in bus.request_all(bus.keys.health(service), samples.all_samples()["Empty"], Health)
        if isinstance(h, Health)
    ]
