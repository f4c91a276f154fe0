"""The base every gta2 service process stands on.

A service opens one bus session, serves ``svc/<name>/health``, declares its queryables and
subscriptions in :meth:`Service.setup`, then declares its liveliness token
``alive/<name>/<instance>`` (so "alive" means "ready"), runs :meth:`Service.catch_up` to resume
work it missed while down, and waits until SIGTERM/SIGINT. Logic lives in plain classes below
the service; the service is wiring.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import socket
import sys
import threading
import time
from typing import Any, ClassVar

from common import __version__
from common.contracts.artifact import Stage
from common.contracts.errors import Gta2Error
from common.contracts.messages import Empty, Health, RoleInfo, WorkItem
from common.runtime.bus import Bus
from common.runtime.settings import Settings, load_settings
from common.runtime.stage_worker import StageOutput, StageWorker
from common.runtime.store_client import StoreClient

LOG_FORMAT = "%(asctime)s %(levelname)s %(name)s[%(process)d]: %(message)s"


def configure_logging(level: str) -> None:
    """Log to stderr in one format for every service."""
    logging.basicConfig(level=level.upper(), format=LOG_FORMAT, stream=sys.stderr, force=True)


def default_instance() -> str:
    """``<host>-<pid>``: unique per process on a host."""
    host = "".join(c if c.isalnum() or c in "-_" else "-" for c in socket.gethostname())
    return f"{host or 'host'}-{os.getpid()}"


class Service:
    """Subclass, set ``name``, override the hooks; start with :func:`run_service`."""

    name: ClassVar[str] = "service"
    bus_mode: ClassVar[str | None] = None
    """Zenoh mode of this service's session; None means the settings' ``bus.mode``."""

    def __init__(self, settings: Settings, instance: str | None = None) -> None:
        self.settings = settings
        self.instance = instance or default_instance()
        self.log = logging.getLogger(f"gta2.{self.name}")
        self._stop = threading.Event()
        self._started = time.monotonic()
        self.bus: Bus | None = None

    # --- hooks --------------------------------------------------------------------------
    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        """Add service-specific command-line options."""

    @classmethod
    def from_arguments(cls, settings: Settings, args: argparse.Namespace) -> Service:
        """Build the service from settings and parsed options."""
        return cls(settings, instance=args.instance)

    def setup(self, bus: Bus) -> None:
        """Declare queryables and subscriptions."""

    def catch_up(self) -> None:
        """Resume work that arrived while the service was down."""

    def teardown(self) -> None:
        """Release resources before the session closes."""

    def roles(self) -> dict[str, RoleInfo]:
        """Provider/model of each role this service hosts (shown by ``gta2 status``)."""
        return {}

    def queue_depth(self) -> int:
        """Work items waiting."""
        return 0

    def health_detail(self) -> dict[str, str]:
        """Extra facts for the health reply."""
        return {}

    # --- running ------------------------------------------------------------------------
    def health(self) -> Health:
        """This instance's health."""
        return Health(
            service=self.name,
            instance=self.instance,
            version=__version__,
            pid=os.getpid(),
            uptime_s=time.monotonic() - self._started,
            queue_depth=self.queue_depth(),
            roles=self.roles(),
            detail=self.health_detail(),
        )

    def stop(self) -> None:
        """Ask :meth:`run` to return (safe from signal handlers and other threads)."""
        self._stop.set()

    @property
    def stopping(self) -> bool:
        """True once a stop was requested."""
        return self._stop.is_set()

    def run(self) -> None:
        """Open the bus, set up, become alive, catch up, and serve until stopped."""
        with Bus(self.settings.bus, name=self.name, mode=self.bus_mode) as bus:
            self.bus = bus
            bus.serve(bus.keys.health(self.name), Empty, lambda _req, _key: self.health())
            self.setup(bus)
            bus.declare_token(bus.keys.alive(self.name, self.instance))
            self.log.info("%s %s alive (prefix %s)", self.name, self.instance, bus.keys.prefix)
            try:
                self.catch_up()
            except Gta2Error as exc:
                self.log.warning("catch-up incomplete: %s", exc)
            self._stop.wait()
            self.log.info("%s %s stopping", self.name, self.instance)
            self.teardown()
        self.bus = None


class StageService(Service):
    """A service that produces one stage of every run.

    Subclasses set ``stage`` and implement :meth:`process`; :meth:`prepare` builds what
    ``process`` needs (providers, caches) before work starts. The :class:`StageWorker` finds
    the work, commits outputs and error records, and catches up after a restart.
    """

    stage: ClassVar[Stage]

    def worker_options(self) -> dict[str, Any]:
        """Extra :class:`StageWorker` options (``partition``, ``robot_id``, ``attempts``…)."""
        return {}

    def prepare(self, bus: Bus) -> None:
        """Build what :meth:`process` needs; ``self.store`` is ready."""

    def process(self, item: WorkItem) -> StageOutput:
        """The stage output of one work item."""
        raise NotImplementedError

    def release(self) -> None:
        """Free what :meth:`prepare` built (after the worker stopped)."""

    def setup(self, bus: Bus) -> None:
        self.store = StoreClient(bus)
        self.prepare(bus)
        self.worker = StageWorker(
            stage=self.stage,
            bus=bus,
            store=self.store,
            process=self.process,
            producer=f"{self.name}/{self.instance}",
            **self.worker_options(),
        )
        self.worker.start()

    def catch_up(self) -> None:
        self.worker.catch_up()

    def teardown(self) -> None:
        self.worker.stop()
        self.release()

    def queue_depth(self) -> int:
        return self.worker.queue_depth()


def run_service(service_cls: type[Service], argv: list[str] | None = None) -> int:
    """Entry point of a service process: options, settings, logging, signals, run."""
    parser = argparse.ArgumentParser(
        prog=f"gta2-{service_cls.name}", description=(service_cls.__doc__ or "").strip()
    )
    parser.add_argument("--instance", help="instance name (default: <host>-<pid>)")
    parser.add_argument("--log-level", help="override settings.log_level")
    service_cls.add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        settings = load_settings()
    except Gta2Error as exc:
        configure_logging("INFO")
        logging.getLogger("gta2").error("%s", exc)
        return 2
    configure_logging(args.log_level or settings.log_level)
    try:
        service = service_cls.from_arguments(settings, args)
    except Gta2Error as exc:
        logging.getLogger(f"gta2.{service_cls.name}").error("cannot start: %s", exc)
        return 2

    def on_signal(signum: int, _frame: object) -> None:
        service.log.info("received %s", signal.Signals(signum).name)
        service.stop()

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    service.run()
    return 0
