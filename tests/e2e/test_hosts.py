"""Three hosts in Linux network namespaces, one Zenoh router each, the routers linked to one
another over mutual TLS with access control, each host started by ``gta2 up`` with its
``host.services`` (as ``deploy/hosts/`` sets them): control (store, agents, compiler, viz),
perception (grounding) and cell (sim_robot, executor). A task submitted on the control host
runs across all three; with the perception host's link cut for 5 s mid-run, the run still
ends with a verdict or a stored reason."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from contextlib import ExitStack

import pytest

from clients.cli.security import holders
from common.runtime.certs import make_certificates
from common.runtime.settings import REPO_ROOT
from tests.e2e.conftest import supervised
from tests.support.deployment import Deployment, wait_for
from tests.support.hosts import Lan, lan

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(os.geteuid() != 0, reason="network namespaces need root"),
]

SERVICES = {
    "control": ("router", "store", "agents", "compiler", "viz"),
    "perception": ("router", "grounding"),
    "cell": ("router", "sim_robot", "executor"),
}
ROUTER_PORT = 7447


def _endpoint(address: str, port: int = ROUTER_PORT) -> str:
    return f'["tcp/{address}:{port}"]'


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """The three hosts with their services; yields (network, one Deployment per host)."""
    root = tmp_path_factory.mktemp("hosts")
    with lan(list(SERVICES)) as network:
        prefix = f"h{os.getpid()}"
        addresses = [h.address for h in network.hosts.values()]
        make_certificates(root / "certs", holders(), hosts=addresses)
        hosts: dict[str, Deployment] = {}
        for name, host in network.hosts.items():
            others = [
                f"tcp/{h.address}:{ROUTER_PORT}" for n, h in network.hosts.items() if n != name
            ]
            hosts[name] = Deployment(
                data_dir=root / name,
                prefix=prefix,
                launcher=host.launcher,
                extra_env={
                    "GTA2_BUS__CONNECT": _endpoint(host.address),
                    "GTA2_BUS__ROUTER_LISTEN": _endpoint(host.address),
                    "GTA2_BUS__LISTEN": _endpoint(host.address, 0),
                    "GTA2_BUS__ROUTER_CONNECT": "[" + ", ".join(f'"{e}"' for e in others) + "]",
                    "GTA2_BUS__SECURITY__MODE": "tls+acl",
                    "GTA2_BUS__SECURITY__CERTS_DIR": str(root / "certs"),
                },
            )
            hosts[name].extra_env["GTA2_HOST__SERVICES"] = json.dumps(SERVICES[name])
        with ExitStack() as running:
            for deployment in hosts.values():
                running.enter_context(supervised(deployment))
            yield network, hosts


def _submit(control: Deployment, seed: int) -> subprocess.Popen:
    return subprocess.Popen(
        [
            *control.launcher,
            sys.executable,
            "-m",
            "clients.cli.main",
            "submit",
            "Put the ball into the basket",
            "--scene",
            "ball_basket",
            "--seed",
            str(seed),
            "--wait",
        ],
        cwd=REPO_ROOT,
        env=control.env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def _submitted(control: Deployment, seed: int) -> tuple[subprocess.Popen, str]:
    """Submit until the store admits it (the cell's robot may still be starting)."""
    found: list[tuple[subprocess.Popen, str]] = []

    def admitted() -> bool:
        process = _submit(control, seed)
        assert process.stdout is not None
        first = process.stdout.readline().strip()
        if process.poll() is not None or " " in first or not first:
            process.wait(timeout=60)
            return False
        found.append((process, first))
        return True

    wait_for(admitted, 180, "the store to admit a run for sim0", interval_s=1.0)
    return found[0]


def test_a_task_submitted_on_one_host_runs_across_three(lab):
    _network, hosts = lab
    process, run_id = _submitted(hosts["control"], seed=4)
    out, _ = process.communicate(timeout=600)
    assert f"run {run_id}: SUCCESS" in out, out
    assert f"run {run_id} submitted" in _log(hosts["control"], "store")
    assert f"grounding v1 of {run_id} committed" in _log(hosts["perception"], "grounding")
    assert f"execution v1 of {run_id} committed" in _log(hosts["cell"], "executor")
    assert not (hosts["control"].data_dir / "logs" / "grounding.log").exists()


def _log(host: Deployment, program: str) -> str:
    return (host.data_dir / "logs" / f"{program}.log").read_text(errors="replace")


def test_a_link_cut_for_5_s_mid_run_ends_the_run_with_a_verdict_or_a_stored_reason(lab):
    network: Lan = lab[0]
    hosts = lab[1]
    process, run_id = _submitted(hosts["control"], seed=5)
    network.cut("perception")
    time.sleep(5.0)  # the fault itself lasts 5 s: a duration, not a wait for a condition
    network.restore("perception")
    out, _ = process.communicate(timeout=300)
    last = out.strip().splitlines()[-1]
    assert last.startswith(f"run {run_id}: "), out
    assert "SUCCESS" in last or "FAIL" in last or "error" in last.lower(), out
