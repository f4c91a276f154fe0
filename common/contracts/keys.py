"""Every Zenoh key expression of gta2, built in one place (DESIGN §4).

All keys live under a configurable prefix (default ``gta2``) so that several deployments can
share a network. Nothing else in the code base formats key strings.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from common.contracts.errors import ConfigError, did_you_mean
from common.contracts.manifest import check_template
from common.contracts.stages import STAGES, Stage

KEY_CHUNK_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$"
"""An id or name that is one key chunk: no Zenoh wildcards, no '/'."""
_CHUNK = re.compile(KEY_CHUNK_PATTERN)


def check_chunk(value: str, what: str) -> str:
    """Validate one key chunk (an id or name); Zenoh wildcards and '/' are not allowed."""
    if not isinstance(value, str) or not _CHUNK.match(value):
        raise ConfigError(
            f"{what} {value!r} is not usable in a key expression: use letters, digits, '_', "
            "'.', '-' (starting with a letter or digit)"
        )
    return value


@dataclass(frozen=True)
class RunKey:
    """A parsed ``<prefix>/run/<run_id>/...`` key: ``kind`` is a stage, ``error``,
    ``feedback`` or ``telemetry``; ``stage`` is set for stage, error and feedback keys."""

    run_id: str
    kind: str
    stage: Stage | None


@dataclass(frozen=True)
class Keys:
    """Key-expression builder for one deployment prefix."""

    prefix: str = "gta2"

    def __post_init__(self) -> None:
        for chunk in self.prefix.split("/"):
            check_chunk(chunk, "key prefix chunk")

    def _k(self, *chunks: str) -> str:
        return "/".join((self.prefix, *chunks))

    # --- manifest templates ---------------------------------------------------------------
    def expand(self, template: str, **values: str) -> str:
        """A manifest key template (:mod:`common.contracts.manifest`) as a key expression.

        Placeholders given in ``values`` are filled in (each checked as a key chunk); the
        others become ``*``, so the result matches every key the template stands for.
        """
        chunks = []
        for chunk in check_template(template).split("/"):
            if chunk.startswith("{"):
                name = chunk[1:-1]
                chunks.append(check_chunk(values[name], name) if name in values else "*")
            else:
                chunks.append(chunk)
        return self._k(*chunks)

    # --- tasks and runs -----------------------------------------------------------------
    def task_submit(self) -> str:
        """Queryable: TaskRequest → SubmitReply."""
        return self._k("task", "submit")

    def run_stage(self, run_id: str, stage: Stage) -> str:
        """Put: ArtifactAnnouncement after the store commits ``stage`` of a run."""
        return self._k("run", check_chunk(run_id, "run id"), _stage(stage))

    def run_stages(self, run_id: str = "*") -> str:
        """Subscription matching every stage announcement (and other run keys: filter by
        :meth:`parse_run`)."""
        return self._k("run", run_id if run_id == "*" else check_chunk(run_id, "run id"), "*")

    def run_error(self, run_id: str, stage: Stage) -> str:
        """Put: ErrorRecord of a stage that failed."""
        return self._k("run", check_chunk(run_id, "run id"), "error", _stage(stage))

    def run_errors(self, run_id: str = "*") -> str:
        """Subscription to every error record (of one run or of all runs)."""
        return self._k(
            "run", run_id if run_id == "*" else check_chunk(run_id, "run id"), "error", "*"
        )

    def run_feedback(self, run_id: str) -> str:
        """Queryable: Feedback → FeedbackReply (served by the store for every run)."""
        return self._k(
            "run", run_id if run_id == "*" else check_chunk(run_id, "run id"), "feedback"
        )

    def run_feedback_announce(self, run_id: str, stage: Stage) -> str:
        """Put: the committed Feedback, for the service of ``stage``."""
        return self._k("run", check_chunk(run_id, "run id"), "feedback", _stage(stage))

    def run_feedback_announcements(self) -> str:
        """Subscription to every committed feedback."""
        return self._k("run", "*", "feedback", "*")

    def run_telemetry(self, run_id: str) -> str:
        """Put: TelemetryBatch stream of the executor (decimated)."""
        return self._k(
            "run", run_id if run_id == "*" else check_chunk(run_id, "run id"), "telemetry"
        )

    def run_all(self, run_id: str = "*") -> str:
        """Subscription to everything under one run (or all runs)."""
        return self._k("run", run_id if run_id == "*" else check_chunk(run_id, "run id"), "**")

    def parse_run(self, key: str) -> RunKey | None:
        """Parse a run key; None if it is not one."""
        head = self.prefix + "/run/"
        if not str(key).startswith(head):
            return None
        parts = str(key)[len(head) :].split("/")
        if len(parts) == 2 and parts[1] in STAGES:
            return RunKey(parts[0], parts[1], parts[1])  # type: ignore[arg-type]
        if len(parts) == 3 and parts[1] in ("error", "feedback") and parts[2] in STAGES:
            return RunKey(parts[0], parts[1], parts[2])  # type: ignore[arg-type]
        if len(parts) == 2 and parts[1] in ("telemetry", "feedback"):
            return RunKey(parts[0], parts[1], None)
        return None

    # --- store --------------------------------------------------------------------------
    def store(self, operation: str) -> str:
        """Queryable of the store: ``commit``, ``error``, ``read``, ``run``, ``runs``,
        ``pending``, ``skills/save``, ``skills/get``, ``skills/list``."""
        if operation not in STORE_OPERATIONS:
            raise ConfigError(
                f"unknown store operation {operation!r}" + did_you_mean(operation, STORE_OPERATIONS)
            )
        return self._k("store", *operation.split("/"))

    def store_all(self) -> str:
        """Every store queryable."""
        return self._k("store", "**")

    # --- robots -------------------------------------------------------------------------
    def robot(self, robot_id: str, operation: str) -> str:
        """Robot key: queryables ``observe``, ``reset``, ``step``, ``evaluate``; puts
        ``command`` (real-time RobotCommand stream) and ``state`` (RobotState stream)."""
        if operation not in ROBOT_OPERATIONS:
            raise ConfigError(
                f"unknown robot operation {operation!r}" + did_you_mean(operation, ROBOT_OPERATIONS)
            )
        return self._k("robot", check_chunk(robot_id, "robot id"), operation)

    # --- services -----------------------------------------------------------------------
    def health(self, service: str) -> str:
        """Queryable: Empty → Health (every instance of a service answers)."""
        return self._k("svc", check_chunk(service, "service name"), "health")

    def service_call(self, service: str, operation: str) -> str:
        """Queryable of a service's own work outside the stage pipeline: the Vision
        Module's ``reground`` and the compiler's ``compile`` (re-grounding while a program
        runs), the agents' ``prompt`` (what a role's provider is sent for a run)."""
        operations = SERVICE_OPERATIONS.get(service, ())
        if operation not in operations:
            known = [f"{s}/{o}" for s, ops in SERVICE_OPERATIONS.items() for o in ops]
            raise ConfigError(
                f"unknown service operation {service}/{operation}"
                + did_you_mean(f"{service}/{operation}", known)
            )
        return self._k("svc", service, operation)

    def health_all(self) -> str:
        """Every service's health queryable."""
        return self._k("svc", "*", "health")

    def alive(self, service: str, instance: str) -> str:
        """Liveliness token of one service instance."""
        return self._k(
            "alive", check_chunk(service, "service name"), check_chunk(instance, "instance")
        )

    def alive_instances(self, service: str) -> str:
        """Liveliness selector for every instance of one service."""
        return self._k("alive", check_chunk(service, "service name"), "*")

    def alive_all(self) -> str:
        """Liveliness selector for every service instance."""
        return self._k("alive", "*", "*")

    def parse_alive(self, key: str) -> tuple[str, str] | None:
        """``<prefix>/alive/<service>/<instance>`` → (service, instance)."""
        head = self.prefix + "/alive/"
        if not str(key).startswith(head):
            return None
        parts = str(key)[len(head) :].split("/")
        return (parts[0], parts[1]) if len(parts) == 2 else None


STORE_OPERATIONS = (
    "commit",
    "error",
    "read",
    "run",
    "runs",
    "pending",
    "skills/save",
    "skills/get",
    "skills/list",
    "queues",
)
SERVICE_OPERATIONS: dict[str, tuple[str, ...]] = {
    "grounding": ("reground",),
    "compiler": ("compile",),
    "agents": ("prompt",),
}
ROBOT_OPERATIONS = ("observe", "reset", "step", "evaluate", "command", "state")


def _stage(stage: str) -> str:
    if stage not in STAGES:
        raise ConfigError(f"unknown stage {stage!r}" + did_you_mean(stage, STAGES))
    return stage
