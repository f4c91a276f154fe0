"""Artifacts: every stage's output, versioned and with lineage; errors and feedback.

A run is a chain of artifacts ``request → observation → {scene_facts, decomposition} →
lifted_skill → {parameters, grounding} → program → execution → evaluation``. Each artifact
records the versions of the inputs it was computed from; a new version of a stage makes its
downstream stale, upstream stays untouched.
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from common.contracts.base import VERSION_MAX, Model, Version
from common.contracts.errors import ConfigError
from common.contracts.grounding import Grounding
from common.contracts.keys import KEY_CHUNK_PATTERN
from common.contracts.observation import Observation
from common.contracts.outcome import Evaluation, Execution
from common.contracts.perturbations import perturbation
from common.contracts.program import Program
from common.contracts.robot import SEED_MAX, RegroundingMode, SensingCondition
from common.contracts.scene import MeasuredScene
from common.contracts.skill import Decomposition, LiftedSkill, ParameterAssignment
from common.contracts.stages import Stage


def utc_now() -> datetime:
    """The current time, timezone-aware UTC."""
    return datetime.now(UTC)


class TaskRequest(Model):
    """A task submission: an instruction to carry out in a scene on a robot.

    ``scene`` and ``seed`` tell the robot which world to reset to (on a real arm a person sets
    the scene); agents never see them. ``skill`` names a stored skill to re-ground instead of
    calling the Task Decomposer and Skill Generator. ``condition`` is the simulator's sensing
    condition (``ideal`` or ``realistic``, DESIGN §8); agents never see it either.
    ``perturbation`` names a disturbance of the suite (:mod:`common.contracts.perturbations`)
    the simulator applies mid-run; ``regrounding`` overrides the executor's
    ``executor.regrounding`` for this run.
    """

    kind: Literal["request"] = "request"
    instruction: str = Field(min_length=1, max_length=2000)
    scene: str = Field(min_length=1, max_length=100, pattern=KEY_CHUNK_PATTERN)
    seed: int = Field(default=0, ge=0, le=SEED_MAX, description="world seed, 0 to 2**32 - 1")
    condition: SensingCondition = "ideal"
    robot_id: str = Field(default="sim0", max_length=100, pattern=KEY_CHUNK_PATTERN)
    skill: str | None = None
    perturbation: str | None = None
    regrounding: RegroundingMode | None = None
    tags: dict[str, str] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _perturbation_of_the_scene(self) -> TaskRequest:
        if self.perturbation is not None:
            try:
                perturbation(self.perturbation, self.scene)
            except ConfigError as exc:
                raise ValueError(exc.message) from None
        return self

    def summary(self, detail: bool = False) -> str:
        """The instruction, robot, scene and seed (the reused skill, the perturbation)."""
        del detail
        skill = f", skill {self.skill}" if self.skill else ""
        disturbed = f", perturbed: {self.perturbation}" if self.perturbation else ""
        return (
            f"{self.instruction!r} on robot {self.robot_id}, scene {self.scene} "
            f"seed {self.seed}{skill}{disturbed}"
        )


StageContent = Annotated[
    TaskRequest
    | Observation
    | MeasuredScene
    | Decomposition
    | LiftedSkill
    | ParameterAssignment
    | Grounding
    | Program
    | Execution
    | Evaluation,
    Field(discriminator="kind"),
]


class ProviderCall(Model):
    """One call an agent made to its provider: what was asked, what came back, its cost.

    Image bytes in ``request`` are replaced by ``{"image_sha256": …}`` to keep artifacts small.
    ``attempt`` numbers the calls of one completion from 1 (retries and re-asks included);
    ``error`` says why a call's answer was not used, ``reasked`` what the model was then told
    (the re-ask, None when the answer was used, the call failed in transport or no re-ask
    was left); ``output`` is the JSON object a call
    produced when it validated (what the replay provider serves); ``role`` names the asking
    role (``task_decomposer``, ``pointing``…).
    """

    provider: str
    model: str
    request: dict[str, Any]
    response: Any
    tokens_in: int = 0
    tokens_out: int = 0
    latency_s: float = 0.0
    attempt: int = 1
    error: str | None = None
    role: str = ""
    output: Any = None
    reasked: str | None = None


class _ContentOfItsStage(Model):
    """Checks that ``content`` is of ``stage`` (the ``kind`` of the content model)."""

    @model_validator(mode="after")
    def _content_matches_stage(self) -> Any:
        content, stage = getattr(self, "content"), getattr(self, "stage")  # noqa: B009
        if content.kind != stage:
            raise ValueError(f"content is a {content.kind!r}, but stage is {stage!r}")
        return self


class StageTiming(Model):
    """Where a producer's time went on one artifact (wall clock, UTC; durations in s).

    ``started_at`` is when it took the work item; ``read_s`` the time spent reading its
    inputs from the store (request, transfer, decoding); ``compute_s`` the rest of its work
    (provider calls, geometry, physics); ``sent_at`` when it sent the commit. With the
    store's ``created_at`` these give the waiting before the work and the commit's transfer
    (:mod:`common.lib.timing`).
    """

    started_at: datetime
    read_s: float = Field(ge=0.0)
    compute_s: float = Field(ge=0.0)
    sent_at: datetime


class Provenance(Model):
    """Who produced an artifact and at what cost (``timing``: where the time went, when the
    producer records it)."""

    producer: str = Field(description="service/instance that committed it")
    provider: str = ""
    model: str = ""
    latency_s: float = 0.0
    tokens_in: int = 0
    tokens_out: int = 0
    calls: list[ProviderCall] = Field(default_factory=list)
    timing: StageTiming | None = None


class RegroundMark(Model):
    """Marks an artifact made while a program ran, at one of its re-observation points.

    A re-observation, the grounding made from it and the program recompiled from that carry
    lineage like every artifact, but they never make another stage stale and are never a
    stage's "latest" version: feedback, retries and re-execution start from the run's chain
    as it was before the execution began (DESIGN §2).
    """

    execution: str = Field(min_length=1, description="id of the execution attempt")
    program: Version = Field(description="version of the program the attempt started with")
    point: Version = Field(description="1-based re-observation point within the attempt")
    step: int = Field(ge=0, le=VERSION_MAX, description="0-based index of the first step left")

    def dedupe_suffix(self) -> str:
        """What makes two re-groundings with the same inputs distinct versions."""
        return f"|reground={self.execution}/{self.point}"


class ArtifactHeader(Model):
    """Identity and lineage of an artifact, without its content (``reground``: made while a
    program ran, see :class:`RegroundMark`; ``content_digest``: the SHA-256, hex, of the
    content's encoding where the store keeps it once as a content-addressed blob — an
    observation — else None; ``content_bytes``: the size of that encoding, bytes, where the
    store has said it)."""

    run_id: str
    stage: Stage
    version: Version
    inputs: dict[Stage, Version] = Field(default_factory=dict)
    feedback_id: str | None = None
    provenance: Provenance
    created_at: datetime
    reground: RegroundMark | None = None
    content_digest: str | None = Field(default=None, pattern=r"^[0-9a-f]{64}$")
    content_bytes: int | None = Field(default=None, ge=0)


class Artifact(ArtifactHeader, _ContentOfItsStage):
    """A committed artifact: header plus the stage's content."""

    content: StageContent

    def header(self) -> ArtifactHeader:
        """The header alone (for listings that must not carry images)."""
        return ArtifactHeader.model_validate(self.model_dump(exclude={"content"}))

    def summary(self, detail: bool = False) -> str:
        """``stage vN: <the content's summary>``."""
        return f"{self.stage} v{self.version}: {self.content.summary(detail)}"


class _StageOfRun(Model):
    """What a stage's output (or failure) was computed from: run, stage, input versions and
    the feedback that asked for it (``reground``: made while a program ran)."""

    run_id: str
    stage: Stage
    inputs: dict[Stage, Version] = Field(default_factory=dict)
    feedback_id: str | None = None
    reground: RegroundMark | None = None


class ArtifactCommit(_StageOfRun, _ContentOfItsStage):
    """A request to the store to commit a new version of a stage.

    Committing the same (run, stage, inputs, feedback_id) twice returns the first version:
    processing is idempotent.
    """

    provenance: Provenance
    content: StageContent


class ErrorRecord(_StageOfRun):
    """A stage that could not produce its output, stored like an artifact."""

    code: str
    reason: str
    retryable: bool = False
    hint: str = ""
    cause: Stage | None = Field(
        default=None,
        description="the input stage whose content caused the failure (its agent is asked to "
        "repair it, see Feedback.origin)",
    )
    producer: str = ""
    created_at: datetime = Field(default_factory=utc_now)
    id: int | None = Field(default=None, ge=1, le=2**63 - 1)

    def summary(self, detail: bool = False) -> str:
        """``stage FAILED [code]: reason (hint: …)``."""
        del detail
        hint = f" (hint: {self.hint})" if self.hint else ""
        return f"{self.stage} FAILED [{self.code}]: {self.reason}{hint}"


class Feedback(Model):
    """Targeted feedback to one stage: text for its agent, a structured edit, or a retry.

    Exactly one of ``text``, ``edit`` and ``retry`` is given. ``edit`` maps dotted paths or
    parameter/feature names to new values in text (``hover_height=0.2``, ``0.2 m``).
    ``id`` and ``created_at`` are assigned by the store.
    """

    run_id: str
    stage: Stage
    text: str | None = None
    edit: dict[str, str] | None = None
    retry: bool = False
    origin: Literal["user", "repair"] = Field(
        default="user",
        description="user: a person's; repair: a later stage's error sent back to the agent "
        "whose output caused it (at most agents.max_repairs rounds per stage and run)",
    )
    inline: bool = Field(
        default=False,
        description="a repair asked inside the agent's own completion (a re-ask of an answer "
        "that did not validate, at most the provider's max_reasks): recorded, never pending",
    )
    id: str | None = None
    created_at: datetime | None = None

    @model_validator(mode="after")
    def _exactly_one(self) -> Feedback:
        given = [
            name
            for name, value in (
                ("text", self.text),
                ("edit", self.edit),
                ("retry", self.retry or None),
            )
            if value
        ]
        if len(given) != 1:
            raise ValueError(
                f"give exactly one of text, edit, retry (got {', '.join(given) or 'none'})"
            )
        if self.stage in ("request", "observation", "scene_facts", "evaluation") and not self.retry:
            raise ValueError(f"stage {self.stage!r} takes no text or edit feedback; only retry")
        if self.inline and (self.origin != "repair" or not self.text):
            raise ValueError("inline feedback is a repair's text (origin 'repair', text given)")
        return self
