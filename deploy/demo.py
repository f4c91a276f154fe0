"""`make demo`: start the services, run one real task end to end, print the result, stop.

Runs `gta2 up`, submits "Put the ball into the basket" in the ball_basket scene, follows the
run stage by stage with timings, prints the verdict, and always runs `gta2 down`.
"""

from __future__ import annotations

import subprocess
import sys

INSTRUCTION = "Put the ball into the basket"


def gta2(*args: str) -> int:
    return subprocess.call([sys.executable, "-m", "services.cli.main", *args])


def main() -> int:
    if gta2("up") != 0:
        gta2("down")
        return 1
    try:
        run = subprocess.run([sys.executable, "-m", "services.cli.main", "submit", INSTRUCTION,
                              "--scene", "ball_basket", "--seed", "1"],
                             capture_output=True, text=True, check=True).stdout.strip()
        return gta2("show", run)
    finally:
        gta2("down")


if __name__ == "__main__":
    sys.exit(main())
