"""The heuristic agents: rule-based Task Decomposer, Skill Generator and Parameter Setter.

Each role is a callable ``(CompletionRequest) -> output`` for the heuristic provider
(:mod:`common.lib.providers.heuristic`); it reads only ``request.context`` — the instruction,
the observation and the upstream stage outputs — never simulator state. The vocabulary they
understand is documented in this package's README.
"""

from __future__ import annotations

from types import MappingProxyType

from common.lib.providers.heuristic import HeuristicFn
from services.agents.heuristic.decomposer import task_decomposer
from services.agents.heuristic.parameter_setter import parameter_setter
from services.agents.heuristic.skill_generator import skill_generator

HEURISTICS: MappingProxyType[str, HeuristicFn] = MappingProxyType(
    {
        "task_decomposer": task_decomposer,
        "skill_generator": skill_generator,
        "parameter_setter": parameter_setter,
    }
)
"""Role name → its rule-based implementation."""

__all__ = ["HEURISTICS", "parameter_setter", "skill_generator", "task_decomposer"]
