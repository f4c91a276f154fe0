"""The embedded default provider: a role's own rule-based implementation, offline.

The provider layer knows no rules. A role hands it a callable
``(CompletionRequest) -> object`` that works from ``request.context`` (the instruction, the
observation, the upstream stage outputs — never simulator ground truth); the provider
validates what comes back against ``request.schema`` and records it like any other call, so
heuristic runs replay exactly like LLM runs.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import Any, TypeVar

from pydantic import BaseModel

from common.contracts.artifact import ProviderCall
from common.lib.providers.answers import validate_candidate
from common.lib.providers.base import Completion, CompletionFailedError, CompletionRequest, Provider

log = logging.getLogger(__name__)

T = TypeVar("T", bound=BaseModel)

HeuristicFn = Callable[[CompletionRequest[Any]], Any]
"""A role's rule-based answer: a ``request.schema`` instance, or a dict that validates as one."""


def _describe_context(context: dict[str, Any]) -> dict[str, str]:
    # The context holds whole observations (arrays); record what was given, not its bytes.
    return {key: type(value).__name__ for key, value in sorted(context.items())}


class HeuristicProvider(Provider):
    """Answers a role's requests with that role's rules."""

    name = "heuristic"

    def __init__(self, role: str, rules: HeuristicFn, *, model: str = "") -> None:
        super().__init__(role, model or getattr(rules, "__qualname__", type(rules).__name__))
        self.rules = rules

    def complete(self, request: CompletionRequest[T]) -> Completion[T]:
        """Run the rules; an answer that does not validate is a CompletionFailedError."""
        self.check_role(request)
        started = time.perf_counter()
        answer = self.rules(request)  # AgentError and other Gta2Errors propagate as they are
        output = answer.model_dump(mode="json") if isinstance(answer, BaseModel) else answer
        value, problem = validate_candidate(output, request.schema)
        latency_s = time.perf_counter() - started
        call = ProviderCall(
            provider=self.name,
            model=self.model,
            role=request.role,
            request={"schema": request.schema_name, "context": _describe_context(request.context)},
            response=output if _is_json_like(output) else repr(output)[:500],
            latency_s=latency_s,
            error=problem,
            output=output if value is not None else None,
        )
        if value is None:
            raise CompletionFailedError(
                f"{self.role}: heuristic {self.model} produced an invalid "
                f"{request.schema_name}: {problem}",
                calls=[call],
                hint="this is a bug in the role's rules; report it with the run id",
            )
        return Completion(
            value=value, provider=self.name, model=self.model, calls=[call], latency_s=latency_s
        )


def _is_json_like(value: Any) -> bool:
    if value is None or isinstance(value, str | int | float | bool):
        return True
    if isinstance(value, dict):
        return all(isinstance(k, str) and _is_json_like(v) for k, v in value.items())
    if isinstance(value, list):
        return all(_is_json_like(v) for v in value)
    return False
