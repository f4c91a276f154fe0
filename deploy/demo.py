"""`make demo`: start the services, run one real task end to end, print the result, stop.

Runs `gta2 up`, submits "Put the ball into the basket" in the ball_basket scene, follows the
run stage by stage with per-stage timings, prints the verdict and the path of the run's rerun
recording, and always runs `gta2 down`.
"""

from __future__ import annotations

import subprocess
import sys
import time

from common.runtime.bus import Bus
from common.runtime.client import Gta2Client
from common.runtime.recordings import recording_path
from common.runtime.settings import load_settings

INSTRUCTION = "Put the ball into the basket"


def gta2(*args: str) -> int:
    return subprocess.call([sys.executable, "-m", "clients.cli.main", *args])


def wait_for_recording(run_id: str, timeout_s: float = 30.0) -> str:
    settings = load_settings()
    path = recording_path(settings.recordings_dir, run_id)
    with Bus(settings.bus, name="demo") as bus:
        client = Gta2Client(bus)
        newest = client.store.run(run_id).artifacts[-1].created_at.timestamp()
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if path.exists() and path.stat().st_mtime >= newest - 1e-3:
            return str(path)
        time.sleep(0.2)
    return f"{path} (not written yet; see the viz log)"


def main() -> int:
    if gta2("up") != 0:
        gta2("down")
        return 1
    try:
        started = time.monotonic()
        print(f"submitting {INSTRUCTION!r} (scene ball_basket, seed 1, realistic)", flush=True)
        with subprocess.Popen(
            [
                sys.executable,
                "-m",
                "clients.cli.main",
                "submit",
                INSTRUCTION,
                "--scene",
                "ball_basket",
                "--seed",
                "1",
                "--condition",
                "realistic",
                "--wait",
                "--timeout",
                "900",
            ],
            stdout=subprocess.PIPE,
            text=True,
        ) as submitted:
            assert submitted.stdout is not None
            lines = []
            for line in submitted.stdout:  # stage summaries as they are committed
                print(line, end="", flush=True)
                lines.append(line.strip())
        run_id = lines[0] if lines else ""
        if run_id:
            print(f"recording: {wait_for_recording(run_id)}")
            print(
                f"view it with: gta2 view {run_id}   (demo took {time.monotonic() - started:.0f} s)"
            )
        return submitted.returncode
    finally:
        gta2("down")


if __name__ == "__main__":
    sys.exit(main())
