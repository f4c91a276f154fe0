"""``gta2 view``: the viewer command, missing recordings, and a real web viewer on loopback."""

from __future__ import annotations

import argparse
import subprocess
import urllib.request

import pytest

from clients import viewer as view
from clients.cli.main import build_parser
from common.contracts.errors import ConfigError, NotFoundError
from common.runtime.settings import load_settings
from services.viz.recording import write_recording
from tests.services.viz.builders import RUN_ID, full_run
from tests.support.deployment import free_port, listening, wait_for


def _answers(url: str) -> bool:
    try:
        with urllib.request.urlopen(url, timeout=1) as response:
            return response.status == 200
    except OSError:
        return False


def test_the_cli_parses_view_commands():
    args = build_parser().parse_args(["view", "run-1", "--web", "--web-port", "9999"])
    assert (args.command, args.run, args.web, args.web_port, args.live) == (
        "view",
        "run-1",
        True,
        9999,
        False,
    )
    assert build_parser().parse_args(["view", "--live"]).live


def test_missing_recording_and_bad_arguments_say_what_to_do(tmp_path):
    settings = load_settings(data_dir=tmp_path)
    write_recording(full_run(5).record(), settings.recordings_dir)
    args = argparse.Namespace(run="run-nope", live=False, web=True, grpc_port=1, web_port=1)
    with pytest.raises(NotFoundError, match=f"no recording of run 'run-nope'.*{RUN_ID}"):
        view.cmd_view(settings, args, print)
    both = argparse.Namespace(run=RUN_ID, live=True, web=True, grpc_port=1, web_port=1)
    with pytest.raises(ConfigError, match=r"a run id .* or --live"):
        view.cmd_view(settings, both, print)


def test_web_viewer_serves_a_recording_on_loopback(tmp_path):
    path = write_recording(full_run(5).record(), tmp_path)
    grpc_port, web_port = free_port(), free_port()
    command = view.viewer_command(path, web=True, grpc_port=grpc_port, web_port=web_port)
    assert command[1:5] == ["--bind", "127.0.0.1", "--port", str(grpc_port)]
    viewer = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_for(lambda: _answers(f"http://127.0.0.1:{web_port}/"), 30, "the web viewer")
        assert listening(grpc_port)
        assert f"127.0.0.1:{web_port}" in view.web_url(web_port, grpc_port)
    finally:
        viewer.terminate()
        viewer.wait(timeout=10)
    assert not listening(grpc_port)  # stopping the process stopped the viewer
