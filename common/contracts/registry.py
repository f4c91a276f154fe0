"""Every model that crosses the bus, with the schema name and version on its encoding.

A payload's Zenoh encoding is ``application/msgpack;gta2.<Name>/<version>``. Bump a version
when a change would make an old reader misread a new payload.
"""

from __future__ import annotations

from types import MappingProxyType

from common.contracts import (
    artifact,
    messages,
    observation,
    outcome,
    program,
    robot,
    scene,
    skill,
)
from common.contracts import grounding as grounding_schema
from common.contracts.base import Model
from common.contracts.errors import SchemaError, did_you_mean

_MODELS: tuple[type[Model], ...] = (
    artifact.TaskRequest,
    artifact.Artifact,
    artifact.ArtifactHeader,
    artifact.ArtifactCommit,
    artifact.ErrorRecord,
    artifact.Feedback,
    observation.Observation,
    scene.MeasuredScene,
    skill.Decomposition,
    skill.LiftedSkill,
    skill.ParameterAssignment,
    grounding_schema.Grounding,
    program.Program,
    outcome.Execution,
    outcome.Evaluation,
    robot.RobotState,
    robot.RobotCommand,
    robot.StepRequest,
    robot.ResetRequest,
    robot.ResetReply,
    robot.EvaluateRequest,
    messages.ErrorReply,
    messages.Ack,
    messages.Empty,
    messages.RunInfo,
    messages.SubmitReply,
    messages.ArtifactQuery,
    messages.RunQuery,
    messages.RunDetail,
    messages.RunList,
    messages.RunListQuery,
    messages.PendingQuery,
    messages.PendingReply,
    messages.WorkItem,
    messages.Skill,
    messages.SkillSave,
    messages.SkillQuery,
    messages.SkillList,
    messages.ArtifactAnnouncement,
    messages.Health,
    messages.TelemetryBatch,
    messages.CommitReply,
    messages.ArtifactReply,
    messages.FeedbackReply,
    messages.RegroundRequest,
    messages.PromptQuery,
    messages.PromptReply,
    messages.CompileRequest,
    messages.RobotQueue,
    messages.RobotQueues,
)

SCHEMA_VERSIONS: MappingProxyType[str, int] = MappingProxyType({m.__name__: 1 for m in _MODELS})
"""Schema name → current version."""

MODELS: MappingProxyType[str, type[Model]] = MappingProxyType({m.__name__: m for m in _MODELS})
"""Schema name → model class."""


def schema_of(model: type[Model]) -> tuple[str, int]:
    """The (name, version) a model is sent under; unregistered models are an error."""
    name = model.__name__
    if MODELS.get(name) is not model:
        raise SchemaError(f"{name} is not a registered bus schema" + did_you_mean(name, MODELS))
    return name, SCHEMA_VERSIONS[name]


def model_named(name: str, version: int) -> type[Model]:
    """The model registered as ``name``; an unknown name or version is a SchemaError."""
    if name not in MODELS:
        raise SchemaError(f"unknown schema {name!r}" + did_you_mean(name, MODELS))
    if version != SCHEMA_VERSIONS[name]:
        raise SchemaError(
            f"schema {name} version {version} is not supported; this peer speaks "
            f"version {SCHEMA_VERSIONS[name]} (upgrade the older side)"
        )
    return MODELS[name]
