"""A wildcard subscription over real Zenoh: other valid messages on matching keys are
ignored quietly, malformed ones are dropped with a warning, the expected one arrives."""

from __future__ import annotations

import logging

import zenoh

from common.contracts import codec
from common.contracts.messages import ArtifactAnnouncement
from tests.support import samples
from tests.support.deployment import wait_for


def test_run_stage_subscription_skips_telemetry_and_warns_on_garbage(deployment, caplog):
    all_samples = samples.all_samples()
    with deployment.bus() as bus:
        got: list[ArtifactAnnouncement] = []
        bus.subscribe(bus.keys.run_stages(), lambda m, _k: got.append(m), ArtifactAnnouncement)
        with caplog.at_level(logging.DEBUG, logger="common.runtime.bus"):
            bus.put(bus.keys.run_telemetry("r1"), all_samples["TelemetryBatch"])
            payload, encoding = codec.encode(all_samples["ArtifactAnnouncement"])
            bus.session.put(
                bus.keys.run_stage("r1", "program"),
                payload[:-3],
                encoding=zenoh.Encoding(encoding),
            )
            bus.put(bus.keys.run_stage("r1", "decomposition"), all_samples["ArtifactAnnouncement"])
            wait_for(lambda: len(got) == 1, 10, "the announcement")
            wait_for(
                lambda: any("dropped sample" in r.getMessage() for r in caplog.records),
                10,
                "the warning about the truncated payload",
            )
    assert got == [all_samples["ArtifactAnnouncement"]]
    warnings = [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]
    assert len(warnings) == 1 and "/run/r1/program" in warnings[0], warnings
    ignored = [r.getMessage() for r in caplog.records if "ignored sample" in r.getMessage()]
    assert len(ignored) == 1 and "TelemetryBatch" in ignored[0]
