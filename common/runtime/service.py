"""The base every gta2 service process stands on.

A service declares the keys it uses in its manifest (``manifest.toml`` beside the module that
defines the service class; :mod:`common.contracts.manifest`). The base opens one bus session
bound to that manifest (the bus refuses any key the manifest does not declare), runs
:meth:`Service.setup`, declares every served and subscribed key that names a ``handler``
(the service method of that name answers it; ``svc/<name>/health`` is served by
:meth:`Service.answer_health`), then declares its liveliness token ``alive/<name>/<instance>``
(so "alive" means "ready"), runs :meth:`Service.catch_up` to resume work it missed while
down, and waits until SIGTERM/SIGINT. Logic lives in plain classes below the service; the
service is wiring.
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
import tomllib
from functools import cache
from pathlib import Path
from typing import Any, ClassVar

from common import __version__
from common.contracts.artifact import ErrorRecord, Feedback
from common.contracts.errors import ConfigError, Gta2Error
from common.contracts.manifest import KeyDecl, ServiceManifest, with_common_keys
from common.contracts.messages import ArtifactAnnouncement, Empty, Health, RoleInfo, WorkItem
from common.contracts.registry import MODELS
from common.contracts.stages import Stage
from common.runtime.allocator import keep_large_buffers, release_free_memory
from common.runtime.bus import Bus
from common.runtime.lifetime import tie_to_parent
from common.runtime.output import StageOutput
from common.runtime.settings import Settings, load_settings, under_supervisor
from common.runtime.stage_worker import Process, StageWorker
from common.runtime.store_client import StoreClient

LOG_FORMAT = "%(asctime)s %(levelname)s %(name)s[%(process)d]: %(message)s"


def configure_logging(level: str) -> None:
    """Log to stderr in one format for every service."""
    logging.basicConfig(level=level.upper(), format=LOG_FORMAT, stream=sys.stderr, force=True)


@cache
def load_manifest(path: Path) -> ServiceManifest:
    """Read a service manifest file (TOML); a bad file is a ConfigError naming it."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        return with_common_keys(ServiceManifest.model_validate(data))
    except (OSError, tomllib.TOMLDecodeError, ValueError) as exc:
        raise ConfigError(f"cannot read the service manifest {path}: {exc}") from exc


def _models(decl: KeyDecl) -> tuple[type, ...]:
    unknown = [name for name in decl.payload if name not in MODELS]
    if unknown:
        raise ConfigError(
            f"manifest key {decl.key!r} names unknown schema(s) {', '.join(unknown)}; "
            f"registered: {', '.join(MODELS)}"
        )
    return tuple(MODELS[name] for name in decl.payload)


def default_instance() -> str:
    """``<host>-<pid>``: unique per process on a host."""
    host = "".join(c if c.isalnum() or c in "-_" else "-" for c in socket.gethostname())
    return f"{host or 'host'}-{os.getpid()}"


class Service:
    """Subclass, set ``name``, override the hooks; start with :func:`run_service`."""

    name: ClassVar[str] = "service"
    bus_mode: ClassVar[str | None] = None
    """Zenoh mode of this service's session; None means the settings' ``bus.mode``."""

    @classmethod
    def manifest_path(cls) -> Path:
        """``manifest.toml`` beside the module that defines the service class."""
        module = sys.modules[cls.__module__]
        return Path(module.__file__ or ".").resolve().parent / "manifest.toml"

    @classmethod
    def manifest(cls) -> ServiceManifest:
        """The keys this service uses (with the health key every service serves)."""
        manifest = load_manifest(cls.manifest_path())
        if manifest.service != cls.name:
            raise ConfigError(
                f"{cls.manifest_path()} declares service {manifest.service!r}, "
                f"but it sits beside service {cls.name!r}"
            )
        return manifest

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

    def key_values(self) -> dict[str, str]:
        """Values of the manifest placeholders this instance knows (robot id, …)."""
        return {"service": self.name, "instance": self.instance}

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
            zid=str(self.bus.session.zid()) if self.bus is not None else "",
            manifest=self.manifest(),
        )

    def answer_health(self, _request: Empty, _key: str) -> Health:
        """Handler of ``svc/<name>/health``."""
        return self.health()

    def declare(self, bus: Bus) -> None:
        """Declare every served and subscribed key of the manifest that names a handler."""
        values = self.key_values()
        manifest = self.manifest()
        for use in ("serves", "subscribes"):
            for decl in manifest.uses(use):  # type: ignore[arg-type]
                if decl.handler is None or (decl.when and not getattr(self, decl.when)):
                    continue
                handler = getattr(self, decl.handler, None)
                if not callable(handler):
                    raise ConfigError(
                        f"manifest of {self.name}: {use} {decl.key!r} names handler "
                        f"{decl.handler!r}, which {type(self).__name__} does not have"
                    )
                key = bus.keys.expand(decl.key, **values)
                if use == "serves":
                    bus.serve(key, _models(decl), handler)
                else:
                    bus.subscribe(key, handler, _models(decl))

    def stop(self) -> None:
        """Ask :meth:`run` to return (safe from signal handlers and other threads)."""
        self._stop.set()

    @property
    def stopping(self) -> bool:
        """True once a stop was requested."""
        return self._stop.is_set()

    def _serve_until_stopped(self) -> None:
        """Wait for a stop, handing freed heap pages back every ``memory_release_every_s``
        (the bus and the worker threads serve meanwhile)."""
        period = self.settings.memory_release_every_s or None
        while not self._stop.wait(period):
            release_free_memory()

    def run(self) -> None:
        """Open the bus, set up, become alive, catch up, and serve until stopped."""
        bus = Bus(
            self.settings.bus,
            name=self.name,
            mode=self.bus_mode,
            manifest=self.manifest(),
            key_values=self.key_values(),
        )
        with bus:
            self.bus = bus
            self.setup(bus)
            self.declare(bus)
            bus.declare_token(bus.keys.alive(self.name, self.instance))
            self.log.info("%s %s alive (prefix %s)", self.name, self.instance, bus.keys.prefix)
            try:
                self.catch_up()
            except Gta2Error as exc:
                self.log.warning("catch-up incomplete: %s", exc)
            self._serve_until_stopped()
            self.log.info("%s %s stopping", self.name, self.instance)
            self.teardown()
        self.bus = None


class WorkerHost(Service):
    r"""A service whose :class:`StageWorker`\ s (``workers``, made in ``setup``) produce its
    stages: the bus handlers and the health's queue depth are theirs."""

    workers: list[StageWorker]

    def on_announcement(self, announcement: ArtifactAnnouncement, key: str) -> None:
        """Handler of ``run/*/*``: an input stage was committed (manifest ``subscribes``)."""
        for worker in self.workers:
            worker.on_announcement(announcement, key)

    def on_feedback(self, feedback: Feedback, key: str) -> None:
        """Handler of ``run/*/feedback/*``: feedback was committed (manifest ``subscribes``)."""
        for worker in self.workers:
            worker.on_feedback(feedback, key)

    def on_error(self, record: ErrorRecord, key: str) -> None:
        """Handler of ``run/*/error/*``: a stage failed (manifest ``subscribes``, where the
        stage's work waits for earlier runs)."""
        for worker in self.workers:
            worker.on_error(record, key)

    def catch_up(self) -> None:
        for worker in self.workers:
            worker.catch_up()

    def stop_workers(self) -> None:
        """Stop every worker after its current item."""
        for worker in self.workers:
            worker.stop()

    def queue_depth(self) -> int:
        return sum(worker.queue_depth() for worker in self.workers)


class StageService(WorkerHost):
    """A service that produces one stage of every run (or a few: :meth:`stage_processes`).

    Subclasses set ``stage`` and implement :meth:`process`; :meth:`prepare` builds what
    ``process`` needs (providers, caches) before work starts. A :class:`StageWorker` per
    produced stage finds the work, commits outputs and error records, and catches up after a
    restart.
    """

    stage: ClassVar[Stage]

    def worker_options(self) -> dict[str, Any]:
        """Extra :class:`StageWorker` options (``partition``, ``robot_id``, ``attempts``…)."""
        return {}

    def stage_processes(self) -> dict[Stage, Process]:
        """Every stage this service produces → what makes one work item of it (by default
        :attr:`stage`, made by :meth:`process`)."""
        return {self.stage: self.process}

    def prepare(self, bus: Bus) -> None:
        """Build what :meth:`process` needs; ``self.store`` is ready."""

    def process(self, item: WorkItem) -> StageOutput:
        """The stage output of one work item."""
        raise NotImplementedError

    def release(self) -> None:
        """Free what :meth:`prepare` built (after the workers stopped)."""

    @property
    def producer(self) -> str:
        """``service/instance``, as its artifacts' provenance names it."""
        return f"{self.name}/{self.instance}"

    def setup(self, bus: Bus) -> None:
        self.store = StoreClient(bus)
        self.prepare(bus)
        self.workers = [
            StageWorker(
                stage=stage,
                bus=bus,
                store=self.store,
                process=process,
                producer=self.producer,
                max_repairs=self.settings.agents.max_repairs,
                **self.worker_options(),
            )
            for stage, process in self.stage_processes().items()
        ]
        for worker in self.workers:
            worker.start()

    def teardown(self) -> None:
        self.stop_workers()
        self.release()


def run_service(service_cls: type[Service], argv: list[str] | None = None) -> int:
    """Entry point of a service process: options, settings, logging, signals, run; the
    process keeps large payload buffers in its heap (:mod:`common.runtime.allocator`), and
    under supervisord it ends with supervisord (:mod:`common.runtime.lifetime`)."""
    keep_large_buffers()
    if under_supervisor():
        tie_to_parent()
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
