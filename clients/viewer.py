"""``gta2 view RUN`` and ``gta2 view --live``: the rerun viewer on a run's recording.

The viewer is the ``rerun`` binary that ships in the rerun-sdk wheel (run directly, not
through the ``venv/bin/rerun`` wrapper, so that stopping it stops the viewer). A machine
without a display uses ``--web``: the viewer is served over HTTP on 127.0.0.1 and its URL
printed. Servers are always bound to 127.0.0.1 (the binary's default is every interface).

Live watching: ``gta2 view --live`` starts a viewer that listens for SDK streams on
``rerun+http://127.0.0.1:<grpc-port>/proxy``; the viz streams to it when its settings say so
(``GTA2_VIZ__STREAM_TO=<that URL>`` or ``[viz] stream_to`` in the settings file, then restart
the viz, e.g. ``gta2 down && gta2 up``).
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
from collections.abc import Callable
from pathlib import Path

from common.contracts.errors import ConfigError
from common.runtime.recordings import existing_recording
from common.runtime.settings import Settings

LOCALHOST = "127.0.0.1"
DEFAULT_GRPC_PORT = 9876
DEFAULT_WEB_PORT = 9090

Out = Callable[[str], None]


def rerun_binary() -> Path:
    """The viewer binary inside the installed ``rerun_cli`` package."""
    spec = importlib.util.find_spec("rerun_cli")
    if spec is None or spec.origin is None:
        raise ConfigError("the rerun viewer is not installed; pip install 'rerun-sdk>=0.41,<0.42'")
    binary = Path(spec.origin).parent / "rerun"
    if not binary.is_file():
        raise ConfigError(f"the rerun viewer binary is missing at {binary}; reinstall rerun-sdk")
    return binary


def grpc_url(port: int) -> str:
    """The URL an SDK streams to (``viz.stream_to``)."""
    return f"rerun+http://{LOCALHOST}:{port}/proxy"


def web_url(web_port: int, grpc_port: int) -> str:
    """The browser address of a web viewer serving the gRPC server on ``grpc_port``."""
    return (
        f"http://{LOCALHOST}:{web_port}/?url=rerun%2Bhttp%3A%2F%2F{LOCALHOST}%3A{grpc_port}%2Fproxy"
    )


def viewer_command(path: Path | None, *, web: bool, grpc_port: int, web_port: int) -> list[str]:
    """The viewer's command line: on a recording (``path``) or, with None, listening live."""
    command = [str(rerun_binary()), "--bind", LOCALHOST, "--port", str(grpc_port)]
    if web:
        command += ["--serve-web", "--web-viewer-port", str(web_port)]
    return command + ([str(path)] if path is not None else [])


def announce(args: argparse.Namespace, path: Path | None, out: Out) -> None:
    """Say what was started and where to look."""
    if path is not None:
        out(f"recording {path}")
    if args.web:
        out(f"web viewer: {web_url(args.web_port, args.grpc_port)}")
    if args.live:
        url = grpc_url(args.grpc_port)
        out(f"live viewer listening on {url}")
        out(
            f"point the viz at it: GTA2_VIZ__STREAM_TO={url} (or [viz] stream_to in the "
            "settings file), then restart the viz, e.g. 'gta2 down && gta2 up'"
        )
    out("Ctrl-C stops the viewer")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``gta2 view``."""
    parser.add_argument("run", nargs="?", help="run id (its recording in <data_dir>/recordings)")
    parser.add_argument(
        "--live",
        action="store_true",
        help="start a viewer that the viz streams to while runs happen",
    )
    parser.add_argument(
        "--web",
        action="store_true",
        help="serve the viewer over HTTP on 127.0.0.1 (no display needed)",
    )
    parser.add_argument(
        "--grpc-port",
        type=int,
        default=DEFAULT_GRPC_PORT,
        help="port the viewer's gRPC server listens on",
    )
    parser.add_argument(
        "--web-port", type=int, default=DEFAULT_WEB_PORT, help="port of the web viewer (with --web)"
    )


def cmd_view(settings: Settings, args: argparse.Namespace, out: Out) -> int:
    """Open the viewer; returns its exit status once it stops."""
    if bool(args.run) == bool(args.live):
        raise ConfigError("give a run id (gta2 view RUN) or --live, not both or neither")
    path = existing_recording(settings.recordings_dir, args.run) if args.run else None
    command = viewer_command(path, web=args.web, grpc_port=args.grpc_port, web_port=args.web_port)
    viewer = subprocess.Popen(command)
    announce(args, path, out)
    try:
        return viewer.wait()
    except KeyboardInterrupt:
        viewer.terminate()
        try:
            viewer.wait(timeout=10)
        except subprocess.TimeoutExpired:
            viewer.kill()
        return 130
