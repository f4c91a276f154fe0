"""Serve an earlier run's recorded answers again: an exact rerun with no network.

Every provider records, per call, the JSON object that validated (``ProviderCall.output``)
and the asking role. The replay provider of a role takes that role's recorded answers from
the run's artifacts in commit order and serves them one per request, validated against the
request's schema as a live answer would be. Failed attempts (retries, re-asks) are skipped:
replay reproduces the outputs, not the detours. Running out of answers, or a run with no
answers for the role, is a ProviderError that says so.

The recorded calls come through :class:`CallSource`, so replay is testable without a bus; the
store client implements it for real runs, :class:`ArtifactCallSource` over artifacts in hand.
"""

from __future__ import annotations

import logging
import time
from collections import deque
from collections.abc import Iterable, Sequence
from typing import Protocol, TypeVar

from pydantic import BaseModel

from common.contracts.artifact import Artifact, ProviderCall
from common.contracts.errors import NotFoundError, ProviderError, did_you_mean
from common.lib.providers.answers import validate_candidate
from common.lib.providers.base import Completion, CompletionFailedError, CompletionRequest, Provider

log = logging.getLogger(__name__)

T = TypeVar("T", bound=BaseModel)


class CallSource(Protocol):
    """Where replay finds a run's recorded provider calls."""

    def provider_calls(self, run_id: str) -> Sequence[ProviderCall]:
        """Every ProviderCall in the run's artifacts, in commit order (calls in order within
        an artifact). An unknown run is a NotFoundError."""
        ...


def calls_in(artifacts: Iterable[Artifact]) -> list[ProviderCall]:
    """The provider calls of ``artifacts``, in the order given."""
    return [call for artifact in artifacts for call in artifact.provenance.calls]


class ArtifactCallSource:
    """A CallSource over artifacts already in hand, kept in the order given (commit order)."""

    def __init__(self, artifacts: Iterable[Artifact]) -> None:
        self._runs: dict[str, list[Artifact]] = {}
        for artifact in artifacts:
            self._runs.setdefault(artifact.run_id, []).append(artifact)

    def provider_calls(self, run_id: str) -> Sequence[ProviderCall]:
        if run_id not in self._runs:
            known = did_you_mean(run_id, self._runs)
            raise NotFoundError(f"no artifacts of run {run_id!r}" + known)
        return calls_in(self._runs[run_id])


def recorded_answers(calls: Iterable[ProviderCall]) -> list[ProviderCall]:
    """The calls whose answer was used: an output recorded and no error."""
    return [call for call in calls if call.output is not None and call.error is None]


class ReplayProvider(Provider):
    """Answers one role with the answers that role got in run ``run_id``.

    Not thread-safe: a role's requests are served in order by one worker.
    """

    name = "replay"

    def __init__(self, role: str, run_id: str, source: CallSource) -> None:
        super().__init__(role, model=f"replay of run {run_id}")
        self.run_id = run_id
        self.source = source
        self.served = 0
        self._answers: deque[ProviderCall] | None = None

    def _load(self) -> deque[ProviderCall]:
        if self._answers is None:
            answers = recorded_answers(self.source.provider_calls(self.run_id))
            mine = [call for call in answers if call.role == self.role]
            if not mine:
                roles = sorted({call.role or "(unnamed)" for call in answers})
                raise ProviderError(
                    f"run {self.run_id!r} recorded no answers for role {self.role!r}; it has "
                    f"answers for: {', '.join(roles) or 'no role at all'}",
                    hint="replay a run that went through this role, or pick another provider",
                )
            self._answers = deque(mine)
        return self._answers

    def complete(self, request: CompletionRequest[T]) -> Completion[T]:
        """The next recorded answer of this role, validated against ``request.schema``."""
        self.check_role(request)
        started = time.perf_counter()
        answers = self._load()
        if not answers:
            raise ProviderError(
                f"replay of run {self.run_id!r}: all {self.served} recorded {self.role} "
                "answers are served, and another was asked for",
                hint="this run asks more of the role than the recorded one did (extra "
                "feedback or retries?)",
            )
        recorded = answers.popleft()
        self.served += 1
        value, problem = validate_candidate(recorded.output, request.schema)
        call = ProviderCall(
            provider=self.name,
            model=recorded.model,
            role=self.role,
            request={
                "replay_of": self.run_id,
                "answer": self.served,
                "recorded_provider": recorded.provider,
                "schema": request.schema_name,
            },
            response=recorded.response,
            latency_s=time.perf_counter() - started,
            error=problem,
            output=recorded.output if value is not None else None,
        )
        if value is None:
            raise CompletionFailedError(
                f"replay of run {self.run_id!r}: recorded {self.role} answer {self.served} is "
                f"not a valid {request.schema_name}: {problem}",
                calls=[call],
                hint="the recorded run used another schema version or role wiring",
            )
        log.debug("%s: replayed answer %d of run %s", self.role, self.served, self.run_id)
        return Completion(
            value=value,
            provider=self.name,
            model=recorded.model,
            calls=[call],
            latency_s=time.perf_counter() - started,
        )
