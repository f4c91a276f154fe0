"""Service manifests: every service declares its keys as data, and the bus holds it to them."""

from __future__ import annotations

import importlib

import pytest

from common.contracts.errors import ConfigError
from common.contracts.keys import Keys
from common.contracts.manifest import KeyDecl, ServiceManifest, with_common_keys
from common.contracts.messages import Empty
from common.contracts.registry import MODELS
from common.runtime.bus import Bus
from common.runtime.service import Service
from common.runtime.settings import BusSettings

SERVICES = ("router", "store", "agents", "grounding", "compiler", "executor", "sim_robot", "viz")


def service_class(name: str) -> type[Service]:
    module = importlib.import_module(f"services.{name}.main")
    return next(
        value
        for value in vars(module).values()
        if isinstance(value, type)
        and issubclass(value, Service)
        and value.__module__ == module.__name__
        and value.name == name
    )


@pytest.mark.parametrize("name", SERVICES)
def test_every_service_has_a_manifest_whose_handlers_and_schemas_exist(name):
    cls = service_class(name)
    manifest = cls.manifest()
    assert manifest.service == name
    assert manifest.serves[0].key == "svc/{service}/health"
    for use in ("serves", "subscribes", "publishes", "queries"):
        for decl in manifest.uses(use):
            assert set(decl.payload) <= set(MODELS), (name, decl.key)
            assert set(decl.reply) <= set(MODELS), (name, decl.key)
            if decl.handler is not None:
                assert callable(getattr(cls, decl.handler, None)), (name, decl.handler)
            if decl.when is not None:
                assert isinstance(getattr(cls, decl.when, None), property), (name, decl.when)


def test_a_bad_template_names_the_chunk_and_the_valid_placeholders():
    with pytest.raises(ValueError, match=r"unknown placeholder \{robot\}; valid: \{run_id\}"):
        KeyDecl(key="robot/{robot}/step", payload=["StepRequest"])
    with pytest.raises(ValueError, match="chunk 'a b'"):
        KeyDecl(key="store/a b", payload=["Empty"])


def test_templates_expand_known_placeholders_and_leave_the_rest_open():
    keys = Keys("gta2")
    assert keys.expand("robot/{robot_id}/step", robot_id="sim3") == "gta2/robot/sim3/step"
    assert keys.expand("run/{run_id}/{stage}") == "gta2/run/*/*"
    with pytest.raises(ConfigError, match="robot_id"):
        keys.expand("robot/{robot_id}/step", robot_id="a/b")


MANIFEST = with_common_keys(
    ServiceManifest(
        service="probe",
        serves=[KeyDecl(key="probe/{robot_id}/ask", payload=["Empty"], reply=["Empty"])],
        publishes=[KeyDecl(key="run/{run_id}/telemetry", payload=["TelemetryBatch"])],
        subscribes=[KeyDecl(key="run/*/error/*", payload=["ErrorRecord"])],
        queries=[KeyDecl(key="store/read", payload=["ArtifactQuery"])],
    )
)


@pytest.fixture
def bus():
    settings = BusSettings(prefix="mf", connect=[], listen=["tcp/127.0.0.1:0"], zenoh_config=None)
    with Bus(settings, name="probe", manifest=MANIFEST, key_values={"robot_id": "r1"}) as bus:
        yield bus


def test_the_bus_allows_what_the_manifest_declares(bus):
    bus.serve("mf/probe/r1/ask", Empty, lambda _r, _k: Empty())
    bus.serve("mf/svc/probe/health", Empty, lambda _r, _k: Empty())
    bus.subscribe("mf/run/*/error/*", lambda _m, _k: None)
    bus.subscribe("mf/run/abc/error/grounding", lambda _m, _k: None)
    bus.put("mf/run/abc/telemetry", Empty())


@pytest.mark.parametrize(
    ("call", "use", "key"),
    [
        (lambda b: b.serve("mf/probe/r2/ask", Empty, lambda _r, _k: Empty()), "serves", "r2"),
        (lambda b: b.serve("mf/store/commit", Empty, lambda _r, _k: Empty()), "serves", "store"),
        (lambda b: b.subscribe("mf/run/**", lambda _m, _k: None), "subscribes", "run/**"),
        (lambda b: b.put("mf/robot/r1/command", Empty()), "publishes", "robot/r1/command"),
        (lambda b: b.request("mf/store/commit", Empty(), Empty, 0.1), "queries", "store/commit"),
    ],
)
def test_the_bus_refuses_an_undeclared_key_naming_it_and_the_manifest(bus, call, use, key):
    with pytest.raises(ConfigError) as caught:
        call(bus)
    message = str(caught.value)
    assert f"service probe {use}" in message and key in message
    assert "services/probe/manifest.toml" in caught.value.hint
