"""The stage table of a run (DESIGN §2): every stage, who produces it, from what.

This is the one declared table of the pipeline. The store reads it to find pending work, the
stage workers to know which announcements wake them, the agents for their roles, the CLI for
``--stage``, the providers' settings for where each role's provider is configured, and the
benchmark's attribution and critic for whom to blame and where to send feedback.

=============  =========  ================  ===========================  ===================
stage          service    role              inputs                       schema
=============  =========  ================  ===========================  ===================
request        store      client            —                            TaskRequest
observation    sim_robot  robot             request                      Observation
scene_facts    grounding  scene_measure     observation                  MeasuredScene
decomposition  agents     task_decomposer   request, observation         Decomposition
lifted_skill   agents     skill_generator   decomposition, observation,  LiftedSkill
                                            scene_facts
parameters     agents     parameter_setter  lifted_skill, observation,   ParameterAssignment
                                            scene_facts
grounding      grounding  vision            lifted_skill, observation    Grounding
program        compiler   compiler          lifted_skill, parameters,    Program
                                            grounding
execution      executor   executor          program                      Execution
evaluation     sim_robot  robot             execution                    Evaluation
=============  =========  ================  ===========================  ===================

The request is committed by the store when a client submits; observation and evaluation come
from the robot driver (the simulator here). The scene facts are the Vision Module's
measurements of every visible object (:mod:`common.contracts.scene`), made while the Task
Decomposer works: the Skill Generator and the Parameter Setter read the same ones whatever
their provider.

A new version of a stage makes every stage :func:`downstream` of it stale; upstream stages are
kept. Roles with a swappable provider name where their provider settings live
(``agents.task_decomposer`` → ``GTA2_AGENTS__TASK_DECOMPOSER__PROVIDER``); the Vision Module's
VLM pointing backend is the provider role ``pointing`` of the ``grounding`` stage.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Literal

from common.contracts.errors import ConfigError, did_you_mean

Stage = Literal[
    "request",
    "observation",
    "scene_facts",
    "decomposition",
    "lifted_skill",
    "parameters",
    "grounding",
    "program",
    "execution",
    "evaluation",
]


@dataclass(frozen=True)
class ProviderRole:
    """A role whose model provider is configured per deployment.

    ``section``/``field`` locate its :class:`~common.runtime.settings.RoleSettings` in the
    settings (``settings.<section>.<field>``).
    """

    name: str
    section: str
    field: str

    @property
    def variable_prefix(self) -> str:
        """The environment-variable prefix of its settings (``GTA2_AGENTS__PARAMETER_SETTER``)."""
        return f"GTA2_{self.section}__{self.field}".upper()


@dataclass(frozen=True)
class StageSpec:
    """One row of the stage table (see the module docstring)."""

    stage: Stage
    service: str
    role: str
    title: str
    inputs: tuple[Stage, ...]
    schema: str
    providers: tuple[ProviderRole, ...] = ()
    aliases: tuple[str, ...] = ()

    @property
    def is_agent(self) -> bool:
        """True for the three language-agent stages (hosted by the agents service)."""
        return self.service == "agents"


def _agent(
    stage: Stage, role: str, title: str, inputs: tuple[Stage, ...], schema: str
) -> StageSpec:
    return StageSpec(
        stage, "agents", role, title, inputs, schema, (ProviderRole(role, "agents", role),)
    )


STAGE_TABLE: tuple[StageSpec, ...] = (
    StageSpec("request", "store", "client", "Task request", (), "TaskRequest"),
    StageSpec("observation", "sim_robot", "robot", "Observation", ("request",), "Observation"),
    StageSpec(
        "scene_facts",
        "grounding",
        "scene_measure",
        "Scene facts",
        ("observation",),
        "MeasuredScene",
        aliases=("measured_scene",),
    ),
    _agent(
        "decomposition",
        "task_decomposer",
        "Task Decomposer",
        ("request", "observation"),
        "Decomposition",
    ),
    _agent(
        "lifted_skill",
        "skill_generator",
        "Skill Generator",
        ("decomposition", "observation", "scene_facts"),
        "LiftedSkill",
    ),
    _agent(
        "parameters",
        "parameter_setter",
        "Parameter Setter",
        ("lifted_skill", "observation", "scene_facts"),
        "ParameterAssignment",
    ),
    StageSpec(
        "grounding",
        "grounding",
        "vision",
        "Vision Module",
        ("lifted_skill", "observation"),
        "Grounding",
        (ProviderRole("pointing", "grounding", "pointing"),),
        aliases=("vision_module",),
    ),
    StageSpec(
        "program",
        "compiler",
        "compiler",
        "Compiler",
        ("lifted_skill", "parameters", "grounding"),
        "Program",
    ),
    StageSpec("execution", "executor", "executor", "Executor", ("program",), "Execution"),
    StageSpec("evaluation", "sim_robot", "robot", "Evaluation", ("execution",), "Evaluation"),
)
"""Every stage of a run, in pipeline order."""

STAGES: tuple[Stage, ...] = tuple(spec.stage for spec in STAGE_TABLE)
"""Stage names in pipeline order."""

SPECS: MappingProxyType[Stage, StageSpec] = MappingProxyType({s.stage: s for s in STAGE_TABLE})
"""Stage → its row."""

STAGE_INPUTS: MappingProxyType[Stage, tuple[Stage, ...]] = MappingProxyType(
    {s.stage: s.inputs for s in STAGE_TABLE}
)
"""Stage → the stages its artifact is computed from."""

ROLE_STAGES: MappingProxyType[str, Stage] = MappingProxyType(
    {
        name: s.stage
        for s in STAGE_TABLE
        if s.role not in ("client", "robot")
        for name in (s.role, *s.aliases)
    }
)
"""Producing role names accepted wherever a stage is expected (``--stage parameter_setter``)."""

AGENT_STAGES: tuple[StageSpec, ...] = tuple(s for s in STAGE_TABLE if s.is_agent)
"""The language-agent stages, in pipeline order."""

PROVIDER_ROLES: MappingProxyType[str, ProviderRole] = MappingProxyType(
    {p.name: p for s in STAGE_TABLE for p in s.providers}
)
"""Role name → where its provider is configured, for every role with a swappable provider."""


def stage_spec(stage: str) -> StageSpec:
    """The row of ``stage``; an unknown name lists the stages."""
    if stage not in SPECS:
        raise ConfigError(f"unknown stage {stage!r}" + did_you_mean(stage, STAGES))
    return SPECS[stage]  # type: ignore[index]


def stage_named(name: str) -> Stage:
    """A stage from its name or its producing role's name."""
    if name in SPECS:
        return name  # type: ignore[return-value]
    if name in ROLE_STAGES:
        return ROLE_STAGES[name]
    raise ConfigError(f"unknown stage {name!r}" + did_you_mean(name, (*STAGES, *ROLE_STAGES)))


def stage_choices() -> str:
    """``decomposition|task_decomposer, …`` for command-line help."""
    return ", ".join(
        "|".join((s.stage, *(r for r, st in ROLE_STAGES.items() if st == s.stage)))
        for s in STAGE_TABLE
        if s.role not in ("client", "robot")
    )


def downstream(stage: Stage) -> tuple[Stage, ...]:
    """Every stage a new version of ``stage`` makes stale (transitively), in pipeline order."""
    found: set[Stage] = set()
    for spec in STAGE_TABLE:  # pipeline order: inputs always come before their consumers
        if stage in spec.inputs or found.intersection(spec.inputs):
            found.add(spec.stage)
    return tuple(s for s in STAGES if s in found)


def consumers(stage: Stage) -> tuple[Stage, ...]:
    """Stages that read ``stage`` directly."""
    return tuple(s.stage for s in STAGE_TABLE if stage in s.inputs)
