"""The one exception hierarchy of gta2.

Every error a service raises on purpose derives from :class:`Gta2Error`. Messages name the bad
value and, where there is a closed set, list the valid alternatives.
"""

from __future__ import annotations

from collections.abc import Iterable


def did_you_mean(value: str, valid: Iterable[str]) -> str:
    """Return ``"; valid: a, b, c"`` for appending to an error message."""
    options = sorted(set(valid))
    return f"; valid: {', '.join(options)}" if options else "; nothing valid is available"


class Gta2Error(Exception):
    """Root of every deliberate gta2 error.

    ``retryable`` tells a caller whether the same request may succeed later (a peer that was
    down, a provider that was overloaded); ``hint`` says how a person can fix it; ``cause``
    names the input stage whose content is at fault (``lifted_skill`` for a feature the
    Vision Module cannot ground, ``parameters`` for a force over the envelope), so that the
    agent that wrote it can be asked to repair it.
    """

    code: str = "error"
    retryable: bool = False
    retry_after_s: float | None = None
    """For a retryable error: how long the caller should wait before asking again (s)."""

    def __init__(
        self,
        message: str,
        *,
        hint: str = "",
        retryable: bool | None = None,
        retry_after_s: float | None = None,
        cause: str | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.hint = hint
        self.cause = cause
        if retryable is not None:
            self.retryable = retryable
        self.retry_after_s = retry_after_s

    def __str__(self) -> str:
        return f"{self.message} (hint: {self.hint})" if self.hint else self.message


class ConfigError(Gta2Error):
    """The settings file, the environment or a command line is wrong."""

    code = "config"


class SchemaError(Gta2Error):
    """A payload does not match the schema it claims, or claims an unknown schema/version."""

    code = "schema"


class UnexpectedSchemaError(SchemaError):
    """A valid payload of a known schema other than the one the receiver expects (a
    wildcard subscription also matches keys that carry other messages)."""


class PayloadTooLargeError(SchemaError):
    """A payload is above the configured ``bus.max_payload_bytes``."""

    code = "payload_too_large"


class NotFoundError(Gta2Error):
    """A run, artifact, skill or other named thing does not exist."""

    code = "not_found"


class ConflictError(Gta2Error):
    """The request contradicts the current state (robot busy, version already taken)."""

    code = "conflict"
    retryable = True


class BusyError(Gta2Error):
    """The service is at its configured bound (a robot's queue is full); ask again after
    ``retry_after_s``."""

    code = "busy"
    retryable = True


class PeerUnavailableError(Gta2Error):
    """No service answered a request in time (it is down, starting, or the key is wrong)."""

    code = "unavailable"
    retryable = True


class PermissionDeniedError(Gta2Error):
    """The bus's access control does not let this identity use a key (``tls+acl`` mode)."""

    code = "denied"


class RemoteError(Gta2Error):
    """A peer answered a request with an error reply; ``code`` is the peer's error code."""

    def __init__(
        self,
        code: str,
        message: str,
        *,
        hint: str = "",
        retryable: bool = False,
        retry_after_s: float | None = None,
    ):
        super().__init__(message, hint=hint, retryable=retryable, retry_after_s=retry_after_s)
        self.code = code


class ValidationFailedError(Gta2Error):
    """A skill, program or parameter set is inconsistent (unknown feature, missing value)."""

    code = "invalid"


class SafetyViolationError(ValidationFailedError):
    """A program leaves the workspace, force or speed envelope."""

    code = "unsafe"


class GroundingError(Gta2Error):
    """A feature cannot be grounded in the observation (unknown object, degenerate axis)."""

    code = "grounding"


class ProviderError(Gta2Error):
    """An LLM/VLM provider failed (transport, rate limit, garbage output after re-asks)."""

    code = "provider"


class AgentError(Gta2Error):
    """An agent cannot produce its output for this input (e.g. an instruction it cannot handle)."""

    code = "agent"


class RobotError(Gta2Error):
    """The robot refused or failed a command (envelope violation, lost connection)."""

    code = "robot"


ERROR_TYPES: dict[str, type[Gta2Error]] = {
    cls.code: cls
    for cls in (
        Gta2Error,
        ConfigError,
        SchemaError,
        PayloadTooLargeError,
        NotFoundError,
        ConflictError,
        BusyError,
        PeerUnavailableError,
        PermissionDeniedError,
        ValidationFailedError,
        SafetyViolationError,
        GroundingError,
        ProviderError,
        AgentError,
        RobotError,
    )
}
