"""The three language-agent roles: what each produces, from what, with which prompt.

The roles are the agent rows of the stage table (:data:`common.contracts.stages.STAGE_TABLE`:
role, stage, inputs, schema); every role also reads the run's instruction from the request.
Each role's provider is chosen independently by ``settings.agents.<role>``
(``GTA2_AGENTS__<ROLE>__PROVIDER`` …), see :func:`role_provider`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Literal

from common.contracts.base import Model
from common.contracts.errors import ConfigError, did_you_mean
from common.contracts.registry import MODELS
from common.contracts.stages import AGENT_STAGES, STAGE_INPUTS, Stage
from common.lib.providers.base import Provider
from common.lib.providers.config import role_settings
from common.lib.providers.heuristic import HeuristicFn
from common.lib.providers.registry import make_provider
from common.lib.providers.replay import CallSource
from common.runtime.settings import Settings

PROMPTS_DIR = Path(__file__).resolve().parent / "prompts"
LIBRARY_FILE = PROMPTS_DIR / "library.md"

RoleName = Literal["task_decomposer", "skill_generator", "parameter_setter"]


@dataclass(frozen=True)
class RoleSpec:
    """One agent role: its stage, its output schema, its prompt file."""

    name: RoleName
    title: str
    stage: Stage
    schema: type[Model]

    @property
    def inputs(self) -> tuple[Stage, ...]:
        """The stages this role's output is computed from (lineage)."""
        return STAGE_INPUTS[self.stage]

    @property
    def prompt_file(self) -> Path:
        """``prompts/<role>.md`` beside this module."""
        return PROMPTS_DIR / f"{self.name}.md"


ROLES: MappingProxyType[str, RoleSpec] = MappingProxyType(
    {
        spec.role: RoleSpec(spec.role, spec.title, spec.stage, MODELS[spec.schema])  # type: ignore[arg-type]
        for spec in AGENT_STAGES
    }
)
"""Role name → its spec, in pipeline order (the agent rows of the stage table)."""


def role_spec(name: str) -> RoleSpec:
    """The spec of role ``name``; an unknown name lists the roles."""
    if name not in ROLES:
        raise ConfigError(f"unknown agent role {name!r}" + did_you_mean(name, ROLES))
    return ROLES[name]


def role_for_stage(stage: str) -> RoleSpec:
    """The role that produces ``stage``; a stage no agent produces lists those that do."""
    for spec in ROLES.values():
        if spec.stage == stage:
            return spec
    raise ConfigError(
        f"no agent role produces stage {stage!r}"
        + did_you_mean(stage, [s.stage for s in ROLES.values()])
    )


def role_provider(
    role: str,
    settings: Settings,
    *,
    heuristic: HeuristicFn | None = None,
    calls: CallSource | None = None,
) -> Provider:
    """The provider ``settings.agents.<role>`` selects, checked now (at service start).

    ``heuristic`` is the role's rule-based implementation (needed when the role is set to
    ``heuristic``); ``calls`` the store client, for ``replay``.
    """
    spec = role_spec(role)
    return make_provider(
        role_settings(settings, spec.name), role=spec.name, heuristic=heuristic, calls=calls
    )
