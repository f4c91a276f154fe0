"""The ``gta2`` command line (DESIGN §1).

gta2 up | down | status
gta2 submit "put the ball into the basket" --scene ball_basket --seed 3 [--condition ideal] --wait
gta2 runs | show RUN | feedback RUN --stage S "text" | edit RUN --stage S k=v
gta2 retry RUN --stage S
gta2 skills [save RUN NAME] | reuse SKILL --scene S --seed N
gta2 view RUN [--web] | view --live [--web]
gta2 bench --tasks all --seeds 1000-1019 [--condition realistic|ideal|both] [--parallel 2]
           [--refine 3] [--reuse]
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
from collections.abc import Callable
from typing import get_args

from clients import viewer
from clients.bench import cli as bench_cli
from clients.cli import local_postgres, runs, security, supervisor, system
from clients.cli.runs import PROMPT_ROLES
from common.contracts.errors import Gta2Error
from common.contracts.perturbations import PERTURBATIONS
from common.contracts.robot import RegroundingMode, SensingCondition
from common.contracts.stages import stage_choices
from common.runtime.bus import Bus
from common.runtime.client import Gta2Client
from common.runtime.settings import Settings, load_settings
from common.runtime.store_client import StoreClient


def _add_wait(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--wait", action="store_true", help="follow the run until it ends")
    parser.add_argument("--timeout", type=float, default=900.0, help="seconds to wait")


def _add_scene(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scene", required=True, help="task scene id, e.g. ball_basket")
    parser.add_argument("--seed", type=int, default=0, help="scene randomisation seed")
    parser.add_argument(
        "--condition",
        choices=get_args(SensingCondition),
        default="realistic",
        help="simulator sensing: realistic (noisy camera, detector, clutter) or ideal",
    )
    parser.add_argument("--robot", default=None, help="robot id (default: the first in settings)")
    parser.add_argument("--tag", action="append", help="key=value label for the run")
    parser.add_argument(
        "--perturb",
        choices=list(PERTURBATIONS),
        default=None,
        metavar="NAME",
        help="a scripted disturbance the simulator applies mid-run: " + ", ".join(PERTURBATIONS),
    )
    parser.add_argument(
        "--regrounding",
        choices=get_args(RegroundingMode),
        default=None,
        help="re-ground the running program: off, or at every subtask boundary "
        "(default: executor.regrounding)",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gta2", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log at DEBUG level")
    sub = parser.add_subparsers(dest="command", required=True)

    up = sub.add_parser("up", help="start every service under the supervisor")
    up.add_argument("--timeout", type=float, default=120.0, help="seconds to wait for liveliness")
    up.add_argument(
        "--secure",
        action="store_true",
        help="mutual TLS and access control on the bus (makes certificates where missing)",
    )
    up.add_argument(
        "--store",
        choices=["sqlite", "postgres"],
        help="postgres: run a local PostgreSQL server in <data_dir>/postgres for the store "
        "(default: store.backend)",
    )
    certs = sub.add_parser("certs", help="make the bus's certificates (authority, services, roles)")
    certs.add_argument("--dir", help="where (default: bus.security.certs_dir)")
    certs.add_argument(
        "--hosts", help="comma-separated names/addresses routers are reached at (default: local)"
    )
    sub.add_parser("down", help="stop every service")
    status = sub.add_parser("status", help="which services are alive, their providers")
    status.add_argument(
        "--keys", action="store_true", help="also every key each service serves and uses"
    )

    submit = sub.add_parser("submit", help="submit a task")
    submit.add_argument("instruction")
    _add_scene(submit)
    _add_wait(submit)

    listing = sub.add_parser("runs", help="list runs, newest first")
    listing.add_argument("--limit", type=int, default=20)

    show = sub.add_parser("show", help="every stage's output of a run, as text")
    show.add_argument("run")
    show.add_argument("--detail", action="store_true", help="full skill, grounding and program")
    show.add_argument(
        "--timing",
        action="store_true",
        help="where the run's time went, per stage: waited, read, compute, commit (ms)",
    )

    prompt = sub.add_parser(
        "prompt", help="what a role's provider is sent for a run: text, schema, image hashes"
    )
    prompt.add_argument("role", choices=list(PROMPT_ROLES))
    prompt.add_argument("run")
    prompt.add_argument("--version", type=int, help="the role's output version (default: latest)")
    prompt.add_argument(
        "--body", action="store_true", help="also the JSON body the provider's SDK posts"
    )

    for name, help_text in (
        ("feedback", "text feedback to one stage's agent"),
        ("edit", "structured correction of one stage, no agent"),
        ("retry", "re-run one stage"),
    ):
        p = sub.add_parser(name, help=help_text)
        p.add_argument("run")
        p.add_argument(
            "--stage",
            required=True,
            help=f"stage or role: {stage_choices()}",
        )
        if name == "feedback":
            p.add_argument("text", nargs="+")
        elif name == "edit":
            p.add_argument("pairs", nargs="+", metavar="key=value")
        _add_wait(p)

    skills = sub.add_parser("skills", help="list stored skills, or save one")
    skills.add_argument("action", nargs="?", choices=["list", "save"], default="list")
    skills.add_argument("run", nargs="?")
    skills.add_argument("name", nargs="?")
    skills.add_argument("--description")
    skills.add_argument("--overwrite", action="store_true")

    reuse = sub.add_parser("reuse", help="re-ground a stored skill in a new scene")
    reuse.add_argument("skill")
    reuse.add_argument("--instruction", help="default: the skill's instruction")
    _add_scene(reuse)
    _add_wait(reuse)

    viewer.add_arguments(sub.add_parser("view", help="rerun viewer on a run's recording, or live"))
    bench_cli.add_parser(sub)
    return parser


def _with_client(settings: Settings, handler: Callable, args: argparse.Namespace) -> int:
    with Bus(settings.bus, name="cli") as bus:
        return handler(Gta2Client(bus), args, print)


def _up(settings: Settings, args: argparse.Namespace) -> int:
    if args.secure:
        settings = security.secured(settings)
        print(
            "bus secured (mutual TLS, access control); clients need "
            "GTA2_BUS__SECURITY__MODE=tls+acl"
        )
    if args.store == "postgres":
        server = local_postgres.for_deployment(settings).start()
        store = settings.store.model_copy(
            update={"backend": "postgres", "postgres_dsn": server.database("gta2")}
        )
        settings = settings.model_copy(update={"store": store})
        print(f"store on PostgreSQL {server.dsn('gta2')} (cluster in {server.root})")
    supervisor.start(settings)
    with Bus(settings.bus, name="cli") as bus:
        rows = system.wait_all_alive(settings, bus, args.timeout)
    print(system.format_status(rows))
    return 0


def _status(settings: Settings, args: argparse.Namespace) -> int:
    with Bus(settings.bus, name="cli") as bus:
        print(system.format_status(system.collect_status(settings, bus)))
        try:
            print("\n" + system.format_queues(StoreClient(bus, patience_s=2.0).queues()))
        except Gta2Error as exc:
            print(f"\nqueues: {exc}")
        if args.keys:
            print(system.format_manifests(system.collect_manifests(bus), settings.bus.prefix))
    return 0


def _down(settings: Settings, _args: argparse.Namespace) -> int:
    print("stopped" if supervisor.stop(settings) else "not running")
    server = local_postgres.for_deployment(settings)
    if server.running():
        server.stop()
        print(f"stopped the local PostgreSQL store ({server.root})")
    return 0


def _view(settings: Settings, args: argparse.Namespace) -> int:
    return viewer.cmd_view(settings, args, print)


CLIENT_COMMANDS = {
    "submit": runs.cmd_submit,
    "reuse": runs.cmd_reuse,
    "runs": runs.cmd_runs,
    "show": runs.cmd_show,
    "feedback": runs.cmd_feedback,
    "edit": runs.cmd_edit,
    "retry": runs.cmd_retry,
    "skills": runs.cmd_skills,
    "prompt": runs.cmd_prompt,
}


def _bench(_settings: Settings, args: argparse.Namespace) -> int:
    return bench_cli.run(args)


def _certs(settings: Settings, args: argparse.Namespace) -> int:
    return security.cmd_certs(settings, args, print)


SYSTEM_COMMANDS = {
    "up": _up,
    "down": _down,
    "status": _status,
    "view": _view,
    "bench": _bench,
    "certs": _certs,
}


def _terminated(_signum: int, _frame: object) -> None:
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``gta2`` console script."""
    args = build_parser().parse_args(argv)
    # SIGTERM (a supervisor, `kill`, a CI timeout) unwinds like Ctrl-C, so that what the
    # command started — a bench's private deployment — is stopped, not orphaned
    signal.signal(signal.SIGTERM, _terminated)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        settings = load_settings()
        if getattr(args, "robot", "unset") is None:
            args.robot = settings.robot.ids[0]
        if args.command in SYSTEM_COMMANDS:
            return SYSTEM_COMMANDS[args.command](settings, args)
        return _with_client(settings, CLIENT_COMMANDS[args.command], args)
    except Gta2Error as exc:
        print(f"gta2: error: {exc}", file=sys.stderr)
        return 2
    except TimeoutError as exc:
        print(f"gta2: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
