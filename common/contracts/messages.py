"""Request/reply and stream messages of the services (DESIGN §4)."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import Field

from common.contracts.artifact import (
    Artifact,
    ArtifactHeader,
    ErrorRecord,
    Feedback,
    RegroundMark,
    TaskRequest,
)
from common.contracts.base import Model, Version
from common.contracts.manifest import ServiceManifest
from common.contracts.outcome import Trajectory
from common.contracts.skill import Decomposition, LiftedSkill
from common.contracts.stages import Stage


class ErrorReply(Model):
    """What a queryable answers instead of a result: the problem and how to fix it."""

    code: str
    message: str
    hint: str = ""
    retryable: bool = False
    retry_after_s: float | None = Field(
        default=None, description="when retryable: how long to wait before asking again (s)"
    )


class Ack(Model):
    """A plain acknowledgement."""

    ok: bool = True
    detail: str = ""


class Empty(Model):
    """A request with no fields."""


RunStatus = Literal["running", "completed", "failed", "error"]


class RunInfo(Model):
    """A run: its request and where it stands."""

    run_id: str
    request: TaskRequest
    created_at: datetime
    status: RunStatus = "running"
    success: bool | None = None


class SubmitReply(Model):
    """Answer to a task submission."""

    run_id: str


class ArtifactQuery(Model):
    """Read one artifact; ``version`` None means the latest."""

    run_id: str
    stage: Stage
    version: Version | None = None


class RunQuery(Model):
    """Read a run by id."""

    run_id: str


class RunDetail(Model):
    """Everything recorded about a run, without artifact contents."""

    run: RunInfo
    artifacts: list[ArtifactHeader]
    errors: list[ErrorRecord]
    feedback: list[Feedback]


class RunList(Model):
    """Runs, newest first."""

    runs: list[RunInfo]


class RunListQuery(Model):
    """List runs, newest first."""

    limit: int = Field(default=50, ge=1, le=10000)
    tag: dict[str, str] = Field(default_factory=dict, description="only runs with these tags")


class PendingQuery(Model):
    """Ask the store which runs have work for ``stage``: inputs present, output missing/stale.

    ``robot_id`` restricts to runs on that robot; ``run_id`` to one run.
    """

    stage: Stage
    robot_id: str | None = None
    run_id: str | None = None
    limit: int = Field(default=100, ge=1, le=10000)


class WorkItem(Model):
    """One unit of work for a stage: the input versions to use and the feedback to apply."""

    run_id: str
    stage: Stage
    inputs: dict[Stage, Version]
    request: TaskRequest
    feedback: Feedback | None = None


class PendingReply(Model):
    """Work items, oldest run first; ``waiting``: runs whose work waits for an earlier run of
    the same robot (run id → that run's id; a robot works its runs in submission order)."""

    items: list[WorkItem]
    waiting: dict[str, str] = Field(default_factory=dict)


class Skill(Model):
    """A named, reusable skill: the decomposition and lifted skill of a successful run."""

    name: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
    description: str = ""
    instruction: str
    decomposition: Decomposition
    lifted_skill: LiftedSkill
    source_run: str | None = None
    created_at: datetime | None = None


class SkillSave(Model):
    """Save a run's latest decomposition + lifted skill under ``name``."""

    run_id: str
    name: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
    description: str = ""
    overwrite: bool = False


class SkillQuery(Model):
    """Get a skill by name."""

    name: str


class SkillList(Model):
    """All stored skills (contents included)."""

    skills: list[Skill]


class ArtifactAnnouncement(Model):
    """Published on ``run/<id>/<stage>`` after a commit; content omitted when large."""

    header: ArtifactHeader
    artifact: Artifact | None = None


class RobotQueue(Model):
    """One robot's queue as the store sees it (``gta2 status``)."""

    robot_id: str
    open_runs: int = Field(description="runs neither evaluated nor stopped by an error")
    oldest_wait_s: float | None = Field(
        default=None, description="how long the oldest open run has waited since submission (s)"
    )
    pace_s: float | None = Field(
        default=None, description="median time between the robot's latest evaluations (s)"
    )


class RobotQueues(Model):
    """Every robot's queue (``store/queues``)."""

    robots: list[RobotQueue] = Field(default_factory=list)


class RoleInfo(Model):
    """Which provider and model a role of a service uses."""

    provider: str
    model: str = ""


SCENES_DETAIL = "scenes"
"""The :class:`Health` detail in which a robot driver that simulates its world lists the
scenes it can build (comma separated); a driver of a real arm lists none."""


class Health(Model):
    """A service's answer on ``svc/<service>/health``."""

    service: str
    instance: str
    version: str
    pid: int
    uptime_s: float
    queue_depth: int = 0
    roles: dict[str, RoleInfo] = Field(default_factory=dict)
    detail: dict[str, str] = Field(default_factory=dict)
    zid: str = Field(default="", description="the Zenoh session id of this instance")
    manifest: ServiceManifest | None = Field(
        default=None, description="every key this service serves, subscribes to, publishes"
    )


class TelemetryBatch(Model):
    """A live slice of executor samples for one run (``samples`` rows since the last batch).

    Published on ``run/<id>/telemetry`` while a program runs; the whole decimated trajectory
    also lands in the ``execution`` artifact.
    """

    run_id: str
    attempt: Version = Field(default=1, description="execution version being produced")
    step_names: list[str]
    samples: Trajectory


class CommitReply(Model):
    """The store's answer to a commit: the header as stored (``created`` False if a repeat)."""

    header: ArtifactHeader
    created: bool = True


class ArtifactReply(Model):
    """An artifact read from the store."""

    artifact: Artifact


class PromptQuery(Model):
    """Operator → agents (``svc/agents/prompt``): what ``role``'s provider is sent for a run:
    from the inputs of the role's output version ``version`` (latest when None), or, before
    the role has answered, from the latest inputs."""

    run_id: str
    role: str = Field(description="task_decomposer, skill_generator or parameter_setter")
    version: Version | None = None


class PromptImage(Model):
    """An image of a prompt, by reference (artifacts and replies never carry image bytes)."""

    sha256: str
    width: int
    height: int
    png_bytes: int


class PromptReply(Model):
    """A role's request exactly as built for its provider: the system text, each message's
    parts (text, or ``[image sha256:…]`` where the image goes), the output schema, and the
    request body the provider's SDK posts (images replaced by their references; None for a
    provider that posts nothing, such as the heuristic)."""

    role: str
    provider: str
    model: str = ""
    inputs: dict[Stage, Version]
    system: str
    messages: list[tuple[str, list[str]]] = Field(description="(role, parts) per message")
    images: list[PromptImage] = Field(default_factory=list)
    schema_name: str
    json_schema: dict[str, Any]
    body: dict[str, Any] | None = None


class RegroundRequest(Model):
    """Executor → Vision Module (``svc/grounding/reground``): ground a run's lifted skill
    again in a re-observation taken while its program runs; the reply is the committed
    ``grounding`` (an :class:`ArtifactReply`).

    ``features`` (canonical texts) and every feature they are computed from are grounded
    anew; every other feature — those of the steps already run, and those of the objects in
    ``keep_objects`` (held: they move with the gripper, not as the camera sees them) — keeps
    its value in grounding version ``grounding``.
    """

    run_id: str
    lifted_skill: Version
    observation: Version = Field(description="version of the re-observation")
    grounding: Version = Field(description="the grounding whose values are updated")
    features: list[str] = Field(min_length=1)
    keep_objects: list[str] = Field(default_factory=list)
    subtasks: list[str] = Field(
        default_factory=list,
        description="the remaining subtasks, in order: those whose goal the view shows holds "
        "are named in the grounding's goals_met",
    )
    mark: RegroundMark


class CompileRequest(Model):
    """Executor → compiler (``svc/compiler/compile``): compile a re-grounding into a program;
    the reply is the committed ``program`` (an :class:`ArtifactReply`)."""

    run_id: str
    lifted_skill: Version
    parameters: Version
    grounding: Version
    mark: RegroundMark


class FeedbackReply(Model):
    """Acknowledged feedback with its assigned id."""

    feedback: Feedback
