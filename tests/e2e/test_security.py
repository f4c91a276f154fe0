"""A secured bus (``gta2 up --secure``: mutual TLS, access control from the manifests): an
operator runs a task end to end; nobody without a certificate connects; a viewer reads but
cannot submit; only the executor moves a robot; nobody but the services writes the store.
Each denial is checked at the router, with raw Zenoh sessions that skip the client's own
check, and the router's log names it."""

from __future__ import annotations

import json
import threading

import pytest
import zenoh

from common.contracts import codec
from common.contracts.artifact import TaskRequest
from common.contracts.errors import PermissionDeniedError
from common.contracts.messages import Empty, Health
from common.contracts.robot import RobotCommand, StepRequest
from common.runtime.bus import Bus, zenoh_config
from common.runtime.client import Gta2Client
from common.runtime.store_client import StoreClient
from tests.e2e.conftest import supervised
from tests.support import samples
from tests.support.deployment import Deployment, wait_for

pytestmark = pytest.mark.slow

SECURE = {"GTA2_BUS__SECURITY__MODE": "tls+acl"}


@pytest.fixture(scope="module")
def secure(tmp_path_factory):
    """``gta2 up --secure`` on a private port, prefix and data dir."""
    deployment = Deployment(data_dir=tmp_path_factory.mktemp("secure") / "data")
    with supervised(deployment, "--secure") as printed:
        deployment.extra_env |= SECURE  # clients of this deployment speak its secured bus
        assert "bus secured" in printed
        yield deployment


def _raw(deployment: Deployment, identity: str | None) -> zenoh.Session:
    """A Zenoh session presenting ``identity``'s certificate, with no client-side check."""
    bus = deployment.settings().bus
    config = zenoh_config(bus, identity=identity or "operator")
    if identity is None:  # trusts the authority but presents no certificate
        config.insert_json5(
            "transport/link/tls",
            json.dumps({"root_ca_certificate": str(bus.security.certs_dir / "ca.pem")}),
        )
    return zenoh.open(config)


def _answers(session: zenoh.Session, key: str, message) -> list:
    payload, encoding = codec.encode(message)
    return list(session.get(key, payload=payload, encoding=zenoh.Encoding(encoding), timeout=3))


def _router_denied(deployment: Deployment, who: str, what: str) -> bool:
    log = (deployment.data_dir / "logs" / "router.log").read_text(errors="replace")
    return any(
        f"CertCommonName({who})" in line and f"is unauthorized to {what}" in line
        for line in log.splitlines()
    )


def test_an_operator_runs_a_task_end_to_end_on_the_secured_bus(secure):
    with secure.bus("operator") as bus:
        client = Gta2Client(bus)
        run_id = client.submit(
            TaskRequest(instruction="Put the ball into the basket", scene="ball_basket", seed=3)
        )
        detail = client.wait(run_id, timeout_s=600)
        assert detail.run.status == "completed", [e.summary() for e in detail.errors]
        healths = bus.request_all(bus.keys.health_all(), Empty(), Health)
        assert {h.service for h in healths if isinstance(h, Health)} >= {"store", "executor"}


def test_nobody_without_a_certificate_connects(secure):
    with pytest.raises(zenoh.ZError, match="Unable to connect"):
        _raw(secure, None)
    plain = secure.settings().bus.model_copy(deep=True)
    plain.security.mode = "off"
    plain.mode = "client"
    with pytest.raises(zenoh.ZError, match="Unable to connect"):
        zenoh.open(zenoh_config(plain))


def test_a_viewer_reads_and_follows_runs_but_cannot_submit(secure):
    settings = secure.settings().bus.model_copy(deep=True)
    settings.security.identity = "viewer"
    with Bus(settings, name="viewer") as bus:
        seen = threading.Event()
        bus.subscribe(bus.keys.run_all(), lambda _m, _k: seen.set())
        assert StoreClient(bus).runs(limit=5).runs is not None
        with pytest.raises(PermissionDeniedError, match="'viewer' may not query"):
            StoreClient(bus).submit(samples.request())
        with secure.bus("operator") as operator:
            StoreClient(operator).submit(TaskRequest(instruction="x", scene="ball_basket"))
        wait_for(seen.is_set, 30, "the viewer to see the operator's run announced")
    before = _run_count(secure)
    viewer = _raw(secure, "viewer")
    try:
        request = TaskRequest(instruction="forged", scene="ball_basket")
        assert _answers(viewer, f"{secure.prefix}/task/submit", request) == []
    finally:
        viewer.close()
    assert _run_count(secure) == before
    wait_for(
        lambda: _router_denied(secure, "viewer", "Query (ingress)"), 10, "the router's log line"
    )


def test_only_the_executor_moves_a_robot_and_only_services_write_the_store(secure):
    witness, operator, executor = (_raw(secure, n) for n in ("sim_robot", "operator", "executor"))
    try:
        commands: list[bytes] = []
        command_key = f"{secure.prefix}/robot/sim0/command"
        subscriber = witness.declare_subscriber(
            command_key, lambda s: commands.append(s.payload.to_bytes())
        )
        pose = samples.robot_state().tcp_pose

        def put(session: zenoh.Session, x: float) -> bytes:
            target = pose.model_copy(update={"position": (x, 0.0, 0.3)})
            payload, encoding = codec.encode(RobotCommand(tcp_target=target))
            session.put(command_key, payload, encoding=zenoh.Encoding(encoding))
            return payload

        # the executor's commands reach the robot (once the subscription has propagated)...
        first = put(executor, 0.1)
        wait_for(lambda: first in commands or (put(executor, 0.1) and False), 10, "a command")
        forged = put(operator, 0.2)
        last = put(executor, 0.3)
        wait_for(lambda: last in commands, 10, "the executor's next command")
        assert forged not in commands  # ...the operator's never does

        step = StepRequest(
            command=RobotCommand(tcp_target=samples.robot_state().tcp_pose), duration_s=0.02
        )
        step_key = f"{secure.prefix}/robot/sim0/step"
        assert _answers(operator, step_key, step) == []
        assert len(_answers(executor, step_key, step)) == 1

        commit = samples.artifact_commit("r1", "decomposition", {}, samples.decomposition())
        assert _answers(operator, f"{secure.prefix}/store/commit", commit) == []
        assert len(_answers(executor, f"{secure.prefix}/store/commit", commit)) == 1  # an answer
        subscriber.undeclare()
    finally:
        for session in (witness, operator, executor):
            session.close()
    assert _router_denied(secure, "operator", "Put (ingress)")
    assert _router_denied(secure, "operator", "Query (ingress)")


def _run_count(deployment: Deployment) -> int:
    with deployment.bus("count") as bus:
        return len(StoreClient(bus).runs(limit=1000).runs)
