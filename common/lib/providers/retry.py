"""Retries with backoff on transient transport failures, re-asks on unusable answers.

Who retries: this module, for every network provider alike. The SDKs' own retries are
switched off (``max_retries=0``) so that a 429, a 529, a 5xx or a timeout is handled the same
way for Anthropic, OpenAI-compatible and Gemini servers, and every attempt is recorded.

Per *ask*, a transient failure (HTTP 408/409/429/5xx/529, timeout, connection refused) is
retried up to ``max_retries`` times, sleeping ``backoff_s · 2^n`` (jittered, capped at
``backoff_max_s``, or the server's ``retry-after`` when it sends one). An answer that is not
JSON, or JSON that does not validate against the schema, is *re-asked*: the model sees its
answer and the validation error and tries again, up to ``max_reasks`` times. Then the
completion fails with :class:`~common.lib.providers.base.CompletionFailedError` naming the
last problem.
"""

from __future__ import annotations

import json
import logging
import random
import time
from abc import abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

from pydantic import BaseModel

from common.contracts.artifact import ProviderCall
from common.contracts.errors import ProviderError
from common.lib.providers.answers import parse_json_text, reask_text, validate_candidate
from common.lib.providers.base import Completion, CompletionFailedError, CompletionRequest, Provider
from common.lib.providers.config import require_api_key, require_model
from common.lib.providers.images import image_payloads, redact_images
from common.runtime.settings import RoleSettings

log = logging.getLogger(__name__)

T = TypeVar("T", bound=BaseModel)
C = TypeVar("C")

TRANSIENT_STATUS = frozenset({408, 409, 429})
"""HTTP statuses worth retrying besides every 5xx (529 = Anthropic "overloaded")."""


@dataclass(frozen=True)
class RetryPolicy:
    """Limits and timing of retries (seconds); ``sleep`` is injectable for tests."""

    max_retries: int = 4
    max_reasks: int = 2
    backoff_s: float = 1.0
    backoff_max_s: float = 30.0
    sleep: Callable[[float], None] = time.sleep

    @classmethod
    def from_settings(cls, settings: RoleSettings) -> RetryPolicy:
        """The policy a role's settings ask for."""
        return cls(
            max_retries=settings.max_retries,
            max_reasks=settings.max_reasks,
            backoff_s=settings.backoff_s,
            backoff_max_s=settings.backoff_max_s,
        )

    def delay_s(self, retry: int, retry_after_s: float | None = None) -> float:
        """Seconds to wait before retry number ``retry`` (0 = the first retry)."""
        if retry_after_s is not None and retry_after_s >= 0:
            return min(self.backoff_max_s, retry_after_s)
        ceiling = min(self.backoff_max_s, self.backoff_s * 2.0**retry)
        # Jitter in [½, 1]·ceiling keeps roles that failed together from retrying together.
        return ceiling * (0.5 + 0.5 * random.random())


def is_transient_status(status: int) -> bool:
    """True for HTTP statuses that may succeed if asked again later."""
    return status in TRANSIENT_STATUS or status >= 500


class TransientError(Exception):
    """A failure worth retrying; raised by :meth:`ChatProvider.send`, never escapes it."""

    def __init__(
        self, message: str, *, retry_after_s: float | None = None, response: Any = None
    ) -> None:
        super().__init__(message)
        self.message = message
        self.retry_after_s = retry_after_s
        self.response = response


class RefusedError(ProviderError):
    """The server refused the request for good (400, 401, 404…); asking again cannot help."""

    def __init__(self, message: str, *, hint: str = "", response: Any = None) -> None:
        super().__init__(message, hint=hint, retryable=False)
        self.response = response


def _error_detail(body: Any) -> str:
    if isinstance(body, dict):
        error = body.get("error", body)
        if isinstance(error, dict):
            parts = [str(error[k]) for k in ("type", "message") if error.get(k)]
            return ": ".join(parts)
        return str(error)
    return str(body)[:200] if body else ""


def http_failure(
    status: int, body: Any, retry_after: str | None, *, auth_hint: str
) -> TransientError | RefusedError:
    """The error for an HTTP error status: transient (to retry) or refused (to report)."""
    detail = _error_detail(body)
    message = f"HTTP {status}" + (f" {detail}" if detail else "")
    response = {"status": status, "body": body}
    if is_transient_status(status):
        return TransientError(
            message, retry_after_s=parse_retry_after(retry_after), response=response
        )
    hint = (
        auth_hint
        if status in (401, 403)
        else "the server refused the request; check the model name, base_url and max_tokens"
    )
    return RefusedError(message, hint=hint, response=response)


@dataclass(frozen=True)
class SdkErrors:
    """An SDK's exception classes for a timeout, a failed connection and an HTTP status."""

    timeout: type[Exception]
    connection: type[Exception]
    status: type[Exception]


def send_json(
    create: Callable[[], Any], errors: SdkErrors, *, timeout_s: float, key_variable: str
) -> Any:
    """Call an SDK's ``with_raw_response.create`` and return the response body as JSON,
    turning the SDK's failures into :class:`TransientError` (retry) or :class:`RefusedError`."""
    try:
        raw = create()
    except errors.timeout as exc:
        raise TransientError(f"timed out after {timeout_s:g} s") from exc
    except errors.connection as exc:
        raise TransientError(f"connection failed: {getattr(exc, 'message', exc)}") from exc
    except errors.status as exc:
        response = getattr(exc, "response", None)
        raise http_failure(
            getattr(exc, "status_code", 0),
            getattr(exc, "body", None),
            response.headers.get("retry-after") if response is not None else None,
            auth_hint=f"check the API key in {key_variable}",
        ) from exc
    text = raw.http_response.text
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise TransientError(f"response body is not JSON: {text[:200]!r}") from exc


def parse_retry_after(value: str | None) -> float | None:
    """The seconds of a ``retry-after`` header (HTTP-date forms are ignored)."""
    try:
        return float(value) if value is not None else None
    except ValueError:
        return None


@dataclass
class Reply:
    """One answer from the model.

    ``raw`` is the response body as received (JSON-like); ``candidate`` the object the model
    produced, or None with ``problem`` saying why there is none (malformed JSON, no tool call).
    """

    raw: Any
    candidate: Any = None
    problem: str | None = None
    tokens_in: int = 0
    tokens_out: int = 0
    extra: dict[str, Any] = field(default_factory=dict)

    def parse_text(self, text: str) -> Any:
        """The JSON object in ``text``, or None with :attr:`problem` saying why not."""
        try:
            return parse_json_text(text)
        except ValueError as exc:
            self.problem = str(exc)
            return None


class ChatProvider(Provider, Generic[C]):
    """A network provider: subclasses say how to build, send and extend a conversation.

    ``C`` is the provider's conversation state (its native message list). The retry and
    re-ask loop, and the recording of every call, live here.
    """

    default_key_variable: str
    """The environment variable that holds the API key unless ``api_key_env`` names another."""

    def __init__(self, role: str, config: RoleSettings, policy: RetryPolicy | None = None) -> None:
        super().__init__(role, require_model(role, config))
        self.policy = policy or RetryPolicy.from_settings(config)
        self.key_variable = config.api_key_env or self.default_key_variable
        self.api_key = require_api_key(role, config, self.default_key_variable)
        self.max_tokens = config.max_tokens
        self.timeout_s = config.timeout_s
        self._client: Any = None

    def connect(self, sdk_client: Callable[..., Any], config: RoleSettings) -> None:
        """Build the official SDK's client: this provider's key, base URL and timeout, and no
        retries of the SDK's own (the loop here retries and records every attempt)."""
        self._client = sdk_client(
            api_key=self.api_key, base_url=config.base_url, timeout=config.timeout_s, max_retries=0
        )

    def close(self) -> None:
        if self._client is not None:
            self._client.close()

    def token_limit(self, request: CompletionRequest[Any]) -> int:
        """The answer's token limit: the configured one, raised to what the request needs."""
        return max(self.max_tokens, request.output_tokens)

    @abstractmethod
    def start(self, request: CompletionRequest[Any]) -> C:
        """The conversation that asks ``request``."""

    @abstractmethod
    def request_body(self, conversation: C) -> dict[str, Any]:
        """The JSON body :meth:`send` posts for ``conversation`` (images included)."""

    @abstractmethod
    def send(self, conversation: C) -> Reply:
        """Post one request; raise TransientError to be retried, ProviderError to give up."""

    @abstractmethod
    def reask(self, conversation: C, reply: Reply, text: str) -> None:
        """Append the model's unusable ``reply`` and the correction ``text`` to the conversation."""

    def complete(self, request: CompletionRequest[T]) -> Completion[T]:
        """Ask, retrying transient failures and re-asking unusable answers."""
        self.check_role(request)
        recorder = _Recorder(self, request)
        conversation = self.start(request)
        problem = ""
        for ask in range(self.policy.max_reasks + 1):
            reply, body, latency_s = self._send_with_retries(conversation, recorder)
            value, problem = _judge(reply, request)
            correction = None
            if value is None and ask < self.policy.max_reasks:
                correction = reask_text(problem, request.schema_name)
            recorder.add(
                body, reply, latency_s, problem, output=reply.candidate, reasked=correction
            )
            if value is not None:
                return recorder.completion(value)
            log.warning(
                "%s: %s answer %d/%d unusable: %s",
                self.role,
                self.name,
                ask + 1,
                self.policy.max_reasks + 1,
                problem,
            )
            if correction is not None:
                self.reask(conversation, reply, correction)
        raise CompletionFailedError(
            f"{self.role}: {self.name} ({self.model}) gave no valid {request.schema_name} "
            f"in {self.policy.max_reasks + 1} answers; last problem: {problem}",
            calls=recorder.calls,
            hint="give the stage feedback, raise max_reasks, or configure a stronger model",
            retryable=False,
        )

    def _send_with_retries(
        self, conversation: C, recorder: _Recorder
    ) -> tuple[Reply, dict[str, Any], float]:
        for retry in range(self.policy.max_retries + 1):
            body = recorder.redact(self.request_body(conversation))
            started = time.perf_counter()
            try:
                reply = self.send(conversation)
            except TransientError as exc:
                recorder.add_failure(body, exc.response, time.perf_counter() - started, exc)
                if retry == self.policy.max_retries:
                    raise CompletionFailedError(
                        f"{self.role}: {self.name} ({self.model}) failed "
                        f"{retry + 1} time(s) in a row; last: {exc.message}",
                        calls=recorder.calls,
                        hint="the provider is overloaded or unreachable; retry the stage "
                        "later (gta2 retry RUN --stage STAGE) or raise max_retries",
                        retryable=True,
                    ) from exc
                delay = self.policy.delay_s(retry, exc.retry_after_s)
                log.warning(
                    "%s: %s: %s; retry %d/%d in %.2f s",
                    self.role,
                    self.name,
                    exc.message,
                    retry + 1,
                    self.policy.max_retries,
                    delay,
                )
                self.policy.sleep(delay)
            except ProviderError as exc:
                response = getattr(exc, "response", None)
                recorder.add_failure(body, response, time.perf_counter() - started, exc)
                raise CompletionFailedError(
                    f"{self.role}: {self.name} ({self.model}) refused the request: {exc.message}",
                    calls=recorder.calls,
                    hint=exc.hint,
                    retryable=exc.retryable,
                ) from exc
            else:
                return reply, body, time.perf_counter() - started
        raise AssertionError("unreachable: the loop returns or raises")  # pragma: no cover


def _judge(reply: Reply, request: CompletionRequest[T]) -> tuple[T | None, str]:
    if reply.problem is not None:
        return None, reply.problem
    value, problem = validate_candidate(reply.candidate, request.schema)
    if value is not None and request.check is not None:
        problem = request.check(value)
        if problem:
            return None, problem
    return value, problem or ""


class _Recorder:
    """Collects the ProviderCall records of one completion."""

    def __init__(self, provider: ChatProvider[Any], request: CompletionRequest[Any]) -> None:
        self.provider = provider
        self.role = request.role
        self.payloads = image_payloads(image.png for image in request.images())
        self.calls: list[ProviderCall] = []
        self.started = time.perf_counter()

    def redact(self, body: dict[str, Any]) -> dict[str, Any]:
        return redact_images(body, self.payloads)

    def _call(self, body: dict[str, Any], latency_s: float, **fields: Any) -> ProviderCall:
        return ProviderCall(
            provider=self.provider.name,
            model=self.provider.model,
            role=self.role,
            request=body,
            latency_s=latency_s,
            attempt=len(self.calls) + 1,
            **fields,
        )

    def add(
        self,
        body: dict[str, Any],
        reply: Reply,
        latency_s: float,
        problem: str,
        *,
        output: Any,
        reasked: str | None = None,
    ) -> None:
        self.calls.append(
            self._call(
                body,
                latency_s,
                response=reply.raw,
                tokens_in=reply.tokens_in,
                tokens_out=reply.tokens_out,
                error=problem or None,
                output=None if problem else output,
                reasked=reasked,
            )
        )

    def add_failure(
        self, body: dict[str, Any], response: Any, latency_s: float, exc: Exception
    ) -> None:
        message = getattr(exc, "message", str(exc))
        self.calls.append(self._call(body, latency_s, response=response, error=message))

    def completion(self, value: T) -> Completion[T]:
        return Completion(
            value=value,
            provider=self.provider.name,
            model=self.provider.model,
            calls=self.calls,
            latency_s=time.perf_counter() - self.started,
        )
