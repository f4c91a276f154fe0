"""The whole pipeline with every service a separate process under the supervisor (issue #7):
any Zenoh client can run tasks; targeted feedback recomputes only downstream; stored skills
are re-grounded without the language agents; services killed mid-run are restarted and the
run completes; the run's recording holds every stage."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import zenoh

from common.contracts import codec
from common.contracts.artifact import Feedback, TaskRequest
from common.contracts.messages import Empty, ErrorReply, Health, SkillSave
from common.contracts.stages import downstream
from common.contracts.tasks import TASKS
from common.runtime.client import Gta2Client
from common.runtime.recordings import recording_path
from services.viz.entities import regrounded_keypoint
from tests.e2e.conftest import gta2
from tests.services.viz.readback import read
from tests.support.deployment import service_pid, wait_for

pytestmark = pytest.mark.slow
CLIENT = Path(__file__).with_name("minimal_client.py")


def versions(client: Gta2Client, run_id: str) -> dict[str, int]:
    """Each stage's latest version (re-groundings made while a program ran aside)."""
    return {h.stage: h.version for h in client.latest(run_id).values()}


def test_a_plain_zenoh_msgpack_client_completes_runs_on_three_tasks(system):
    endpoint = f"tcp/127.0.0.1:{system.port}"
    for scene, instruction in (
        ("ball_basket", "Put the ball into the basket"),
        ("close_drawer", "Close the drawer"),
        ("microwave", "Start the microwave"),
    ):
        result = subprocess.run(
            [sys.executable, str(CLIENT), endpoint, system.prefix, scene, "7", instruction],
            capture_output=True,
            text=True,
            timeout=900,
            check=False,
        )
        assert result.returncode == 0, result.stderr
        assert re.match(r"^\S+ (SUCCESS|FAILURE) ", result.stdout), result.stdout


def test_feedback_is_targeted_and_reuse_skips_the_language_agents(system):
    with system.bus() as bus:
        client = Gta2Client(bus)
        run_id = client.submit(
            TaskRequest(instruction="Put the ball into the basket", scene="ball_basket", seed=11)
        )
        detail = client.wait(run_id, timeout_s=900)
        assert detail.run.status == "completed"
        before = versions(client, run_id)

        client.feedback(
            Feedback(run_id=run_id, stage="parameters", text="lift the ball higher before moving")
        )
        client.wait(run_id, timeout_s=900, since=detail)
        after = versions(client, run_id)
        for stage in ("request", "observation", "decomposition", "lifted_skill", "grounding"):
            assert after[stage] == before[stage], stage
        assert_recomputed(client, run_id, before, after, ("parameters", *downstream("parameters")))
        old, new = (
            client.store.read(run_id, "parameters", v).content
            for v in (before["parameters"], after["parameters"])
        )
        assert new.values["lift_height"].value != old.values["lift_height"].value

        detail = client.store.run(run_id)
        client.feedback(Feedback(run_id=run_id, stage="decomposition", text="skip retreat"))
        client.wait(run_id, timeout_s=900, since=detail)
        final = versions(client, run_id)
        assert final["observation"] == after["observation"]
        assert_recomputed(
            client, run_id, after, final, ("decomposition", *downstream("decomposition"))
        )

        client.store.save_skill(SkillSave(run_id=run_id, name="e2e-ball", overwrite=True))
        calls_before = agent_calls(bus)
        reused = client.submit(
            TaskRequest(
                instruction="Put the ball into the basket",
                scene="ball_basket",
                seed=12,
                skill="e2e-ball",
            )
        )
        reuse_detail = client.wait(reused, timeout_s=900)
        assert reuse_detail.run.status == "completed"
        calls_after = agent_calls(bus)
        assert calls_after["task_decomposer"] == calls_before["task_decomposer"]
        assert calls_after["skill_generator"] == calls_before["skill_generator"]
        assert calls_after["parameter_setter"] == calls_before["parameter_setter"] + 1
        providers = {h.stage: h.provenance.provider for h in reuse_detail.artifacts}
        assert providers["decomposition"] == providers["lifted_skill"] == "skill"


def assert_recomputed(client, run_id, before, after, stages) -> None:
    """Each stage has a newer version, computed from the newer versions of its inputs
    (version numbers leave gaps: re-groundings during execution take some)."""
    headers = client.latest(run_id)
    for stage in stages:
        assert after[stage] > before[stage], stage
        for source, version in headers[stage].inputs.items():
            if source in stages:
                assert version == after[source], f"{stage} from {source} v{version}"


def agent_calls(bus) -> dict[str, int]:
    health = bus.request(bus.keys.health("agents"), Empty(), Health)
    return {
        role: int(health.detail.get(f"calls.{role}", "0"))
        for role in ("task_decomposer", "skill_generator", "parameter_setter")
    }


def _pid(system, service: str) -> int:
    with system.bus() as bus:
        return service_pid(bus, service)


def test_services_killed_mid_run_are_restarted_and_the_run_completes(system):
    with system.bus() as bus:
        client = Gta2Client(bus)
        run_id = client.submit(
            TaskRequest(instruction="Close the drawer", scene="close_drawer", seed=13)
        )
        wait_for(lambda: "lifted_skill" in versions(client, run_id), 300, "the lifted skill")
        grounding_pid = _pid(system, "grounding")
        os.kill(grounding_pid, signal.SIGKILL)
        wait_for(lambda: _pid(system, "grounding") != grounding_pid, 120, "grounding restart")
        wait_for(lambda: "program" in versions(client, run_id), 300, "the program")
        executor_pid = _pid(system, "executor")
        os.kill(executor_pid, signal.SIGKILL)
        committed = versions(client, run_id)
        detail = client.wait(run_id, timeout_s=900)
        assert detail.run.status == "completed"
        assert _pid(system, "executor") != executor_pid
        final = versions(client, run_id)
        assert all(final[stage] >= version for stage, version in committed.items())
        for header in client.store.run(run_id).artifacts:  # every committed artifact readable
            client.store.read(run_id, header.stage, header.version)


def test_the_runs_recording_holds_every_stage(system):
    with system.bus() as bus:
        client = Gta2Client(bus)
        runs = [r for r in client.store.runs(limit=50).runs if r.status == "completed"]
        assert runs, "an earlier test completes runs"
        run_id = runs[0].run_id
        path = recording_path(system.settings().recordings_dir, run_id)
        wait_for(
            lambda: path.exists() and "evaluation" in " ".join(read(path).entities),
            60,
            "the recording with the evaluation",
        )
        paths = " ".join(read(path).entities)
        for entity in (
            "scene/camera/rgb",
            "scene/camera/depth",
            "scene/camera/segmentation",
            "scene/points",
            "grounding/keypoints",
            "grounding/axes",
            "stages/decomposition",
            "stages/lifted_skill",
            "stages/parameters",
            "stages/program",
            "robot/tcp",
            "execution/force",
            "evaluation",
        ):
            assert entity in paths, entity


def regrounded_run(client: Gta2Client, **request):
    """Submit a realistic run that re-grounds at subtask boundaries and wait for it: its
    id, its detail and its execution."""
    run_id = client.submit(TaskRequest(condition="realistic", regrounding="subtask", **request))
    detail = client.wait(run_id, timeout_s=900)
    return run_id, detail, client.store.read(run_id, "execution").content


def test_a_basket_moved_after_the_grasp_is_followed_by_regrounding(system):
    """Realistic sensing, the basket moved 10 cm once the ball is grasped: the next subtask
    boundary's re-observation finds it moved, the rest of the program is recompiled, and the
    ball lands in the basket; the re-grounding is lineage in the store, not a new latest."""
    with system.bus() as bus:
        client = Gta2Client(bus)
        run_id, detail, execution = regrounded_run(
            client,
            instruction="Put the ball into the basket",
            scene="ball_basket",
            seed=23,
            perturbation="basket_moved",
        )
        evaluation = client.store.read(run_id, "evaluation").content
        assert evaluation.success, (execution.summary(detail=True), evaluation.message)
        moved = [p for p in execution.regroundings if "basket_rim_center" in p.moved_m]
        assert len(moved) == 1, execution.summary(detail=True)
        assert moved[0].moved_m["basket_rim_center"] == pytest.approx(0.10, abs=0.02)
        assert all(not p.error for p in execution.regroundings)
        point = moved[0]
        grounding = client.store.read(run_id, "grounding", point.grounding)
        program = client.store.read(run_id, "program", point.program)
        assert grounding.inputs["observation"] == point.observation
        assert program.inputs["grounding"] == point.grounding
        assert grounding.reground is not None and grounding.reground.step == point.step
        latest = client.latest(run_id)
        assert latest["program"].version == 1 and latest["grounding"].version == 1
        assert detail.run.status == "completed"
    shown = gta2(system, "show", run_id, "--detail")
    assert f"re-grounded before step {point.step + 1}" in shown.stdout
    path = recording_path(system.settings().recordings_dir, run_id)
    entity = "/" + regrounded_keypoint("basket_rim_center")
    wait_for(
        lambda: path.exists() and entity in read(path).entities,
        60,
        "the re-grounded basket in the recording",
    )
    (chunk,) = read(path).temporal_chunks(entity)
    assert "robot_time_v1" in chunk.to_record_batch().schema.names
    assert f"⟲ re-grounding {grounding.reground.point} while program v1 ran" in shown.stdout


def test_pieces_an_earlier_stroke_swept_in_are_not_swept_again(system):
    """Realistic sweep, re-grounding at subtask boundaries: the first strokes push the other
    pieces into the dustpan; the re-observation sees them there and their subtasks are
    skipped, and the run completes with every piece in."""
    with system.bus() as bus:
        client = Gta2Client(bus)
        run_id, detail, execution = regrounded_run(
            client, instruction=TASKS["sweep"].instruction, scene="sweep", seed=31015
        )
        evaluation = client.store.read(run_id, "evaluation").content
        summary = execution.summary(detail=True)
        assert detail.run.status == "completed" and evaluation.success, summary
        skipped = [s for s in execution.steps if s.status == "skipped"]
        assert skipped, summary
        for step in skipped:
            before = [p for p in execution.regroundings if p.step <= step.index]
            assert step.name in before[-1].goals_met, summary
        assert not any(s.name.startswith("lift") for s in skipped)
    shown = gta2(system, "show", run_id, "--detail")
    assert "goal already holds: " in shown.stdout


def test_an_object_taken_away_ends_the_run_with_a_regrounding_error(system):
    with system.bus() as bus:
        client = Gta2Client(bus)
        run_id, detail, execution = regrounded_run(
            client,
            instruction="Put the ball into the basket",
            scene="ball_basket",
            seed=22,
            perturbation="basket_taken",
        )
        assert execution.status == "aborted"
        assert execution.reason.startswith("re-grounding before step")
        assert "basket" in execution.reason
        records = [e for e in detail.errors if e.stage == "grounding" and e.reground]
        assert len(records) == 2  # the first try and the fresh observation's
        assert all(r.retryable and "basket" in r.reason for r in records)
        assert not client.store.read(run_id, "evaluation").content.success


def test_cli_show_lists_versions_and_feedback(system):
    with system.bus() as bus:
        run_id = Gta2Client(bus).store.runs(limit=50).runs[-1].run_id
    shown = gta2(system, "show", run_id)
    assert shown.returncode == 0 and "== request v1" in shown.stdout


def test_cli_show_timing_splits_every_stage_the_services_produced(system):
    """Every stage a service produced has its waiting, reading, computing and commit times
    (ms, numbers); the request, made by submission, has none."""
    with system.bus() as bus:
        runs = Gta2Client(bus).store.runs(limit=50).runs
    finished = next(r for r in reversed(runs) if r.status == "completed")
    shown = gta2(system, "show", finished.run_id, "--timing")
    assert shown.returncode == 0, shown.stderr
    rows = {
        line.split("|")[1].strip(): [cell.strip() for cell in line.split("|")[2:-1]]
        for line in shown.stdout.splitlines()
        if line.startswith("| ") and " v" in line.split("|")[1]
    }
    assert rows["request v1"][1:] == ["–"] * 4
    for stage in ("observation", "decomposition", "grounding", "program", "execution"):
        at, *parts = rows[f"{stage} v1"]
        assert all(cell.isdigit() for cell in (at, *parts)), (stage, rows[f"{stage} v1"])
    assert int(rows["execution v1"][3]) > int(rows["program v1"][3])  # physics takes longest


SERVICES = ("router", "store", "agents", "grounding", "compiler", "executor", "sim_robot", "viz")


def live_manifests(bus) -> dict[str, Health]:
    """Service → one health reply (with its manifest and Zenoh id) of every service."""

    def collect():
        found = {}
        for health in bus.request_all(bus.keys.health_all(), Empty(), Health, timeout_s=3.0):
            if isinstance(health, Health):
                found.setdefault(health.service, health)
        return found if set(SERVICES) <= set(found) else None

    return wait_for(collect, 60, "a health reply with a manifest from every service")


def declared_queryables(bus, healths: dict[str, Health]) -> dict[str, str]:
    """Concrete key → request schema of every queryable the manifests declare."""
    keys = {}
    for service, health in healths.items():
        for decl in health.manifest.serves:
            key = bus.keys.expand(decl.key, service=service, robot_id="sim0", run_id="r0")
            keys[key] = decl.payload[0]
    return keys


def test_every_declared_key_answers_bad_input_with_an_error_and_keeps_serving(system):
    with system.bus() as bus:
        healths = live_manifests(bus)
        for key, schema in declared_queryables(bus, healths).items():
            for payload, encoding, expected in (
                (b"\xc1\xff", f"application/msgpack;gta2.{schema}/1", "not valid msgpack"),
                (b"\x80", f"application/msgpack;gta2.{schema}/42", "version 42"),
                (b"\x80", "text/plain", "unsupported encoding"),
            ):
                replies = wait_for(
                    lambda k=key, p=payload, e=encoding: list(
                        bus.session.get(k, payload=p, encoding=zenoh.Encoding(e), timeout=5)
                    ),
                    30,
                    key,
                )
                error = replies[0].err
                assert error is not None, f"{key} accepted {payload!r}"
                reply = codec.decode(error.payload.to_bytes(), str(error.encoding), ErrorReply)
                assert expected in reply.message, (key, reply.message)
        for service in SERVICES:
            assert bus.request(bus.keys.health(service), Empty(), Health).pid > 0


def test_nothing_undeclared_is_served_or_subscribed(system):
    """The router's admin space lists every queryable and subscriber with the session that
    declared it; each must be declared by that service's manifest."""
    with system.bus() as bus:
        healths = live_manifests(bus)
        owner = {health.zid: service for service, health in healths.items()}
        allowed = {
            (service, use): [
                zenoh.KeyExpr(bus.keys.expand(d.key, robot_id="sim0", service=service))
                for d in health.manifest.uses(use)
            ]
            for service, health in healths.items()
            for use in ("serves", "subscribes")
        }
        seen = set()
        for use, kind in (("serves", "queryable"), ("subscribes", "subscriber")):
            selector = f"@/*/router/{kind}/{system.prefix}/**"
            for reply in bus.session.get(selector, timeout=5):
                if reply.ok is None:
                    continue
                key = str(reply.ok.key_expr).split(f"/router/{kind}/", 1)[1]
                declared_by = json.loads(reply.ok.payload.to_bytes())
                # a peer's key also lists the router that propagates it; the router's own
                # keys list only the router
                zids = declared_by["peers"] or declared_by["routers"]
                for service in {owner[z] for z in zids if z in owner}:
                    assert any(a.includes(zenoh.KeyExpr(key)) for a in allowed[service, use]), (
                        f"{service} {use} {key}, which its manifest does not declare"
                    )
                    seen.add((service, use, key))
        # every key a manifest binds to a handler is there (lockstep: no real-time streams)
        expected = {
            (service, use, bus.keys.expand(d.key, robot_id="sim0", service=service))
            for service, health in healths.items()
            for use in ("serves", "subscribes")
            for d in health.manifest.uses(use)
            if d.handler and d.when != "realtime"
        }
        assert expected <= seen, sorted(expected - seen)


def test_status_keys_prints_each_live_services_manifest(system):
    shown = gta2(system, "status", "--keys").stdout
    assert f"keys under {system.prefix}/" in shown
    for line in (
        "store: runs, versioned artifacts",
        "serves     task/submit",
        "serves     robot/{robot_id}/step",
        "subscribes run/*/feedback/*",
        "queries    store/pending",
    ):
        assert line in shown, shown
