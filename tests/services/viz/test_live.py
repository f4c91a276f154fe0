"""Live streaming without a viewer: bad URLs are refused by name, and items are dropped
quickly (never blocking) while nobody listens."""

from __future__ import annotations

import pytest

from common.contracts.errors import ConfigError
from services.viz.live import LiveStreams, viewer_address
from tests.services.viz.builders import full_run
from tests.support.deployment import free_port, wait_for


def test_viewer_address_reads_rerun_urls_and_names_bad_ones():
    assert viewer_address("rerun+http://127.0.0.1:9877/proxy") == ("127.0.0.1", 9877)
    assert viewer_address("rerun+http://localhost/proxy") == ("localhost", 9876)
    with pytest.raises(ConfigError, match=r"'http://x:1' is not a rerun gRPC URL"):
        viewer_address("http://x:1")


def test_items_are_dropped_while_no_viewer_listens():
    live = LiveStreams(f"rerun+http://127.0.0.1:{free_port()}/proxy", probe_timeout_s=0.2)
    live.start()
    try:
        record = full_run(5).record()
        for _ in range(3):
            live.push(record)
        wait_for(lambda: live.dropped == 3, 10, "three dropped items")
    finally:
        live.stop()
    assert live.sent == 0
