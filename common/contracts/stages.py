"""The stage graph of a run (DESIGN §2): which stage is computed from which.

The store uses it to find pending work; services use it to know what to subscribe to.
"""

from __future__ import annotations

from types import MappingProxyType

from common.contracts.artifact import STAGES, Stage
from common.contracts.errors import ConfigError, did_you_mean

STAGE_INPUTS: MappingProxyType[Stage, tuple[Stage, ...]] = MappingProxyType(
    {
        "request": (),
        "observation": ("request",),
        "decomposition": ("request", "observation"),
        "lifted_skill": ("decomposition", "observation"),
        "parameters": ("lifted_skill", "observation"),
        "grounding": ("lifted_skill", "observation"),
        "program": ("lifted_skill", "parameters", "grounding"),
        "execution": ("program",),
        "evaluation": ("execution",),
    }
)
"""Stage → the stages its artifact is computed from."""

ROLE_STAGES: MappingProxyType[str, Stage] = MappingProxyType(
    {
        "task_decomposer": "decomposition",
        "skill_generator": "lifted_skill",
        "parameter_setter": "parameters",
        "vision": "grounding",
        "vision_module": "grounding",
        "compiler": "program",
        "executor": "execution",
    }
)
"""Agent/service role names accepted wherever a stage is expected (``--stage parameter_setter``)."""


def stage_named(name: str) -> Stage:
    """A stage from its name or its producing role's name."""
    if name in STAGES:
        return name  # type: ignore[return-value]
    if name in ROLE_STAGES:
        return ROLE_STAGES[name]
    raise ConfigError(f"unknown stage {name!r}" + did_you_mean(name, (*STAGES, *ROLE_STAGES)))


def downstream(stage: Stage) -> tuple[Stage, ...]:
    """Every stage that (transitively) depends on ``stage``, in pipeline order."""
    found: set[Stage] = set()
    changed = True
    while changed:
        changed = False
        for candidate, inputs in STAGE_INPUTS.items():
            if candidate not in found and (stage in inputs or found.intersection(inputs)):
                found.add(candidate)
                changed = True
    return tuple(s for s in STAGES if s in found)


def consumers(stage: Stage) -> tuple[Stage, ...]:
    """Stages that read ``stage`` directly."""
    return tuple(s for s, inputs in STAGE_INPUTS.items() if stage in inputs)
