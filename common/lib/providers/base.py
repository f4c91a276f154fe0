"""The provider interface: a prompt with images in, a validated pydantic object out.

A :class:`CompletionRequest` carries what a language/vision model needs (system text and
messages of text and PNG images) *and* what a non-LLM provider needs (a structured
``context``: the instruction, the observation, the upstream stage outputs). Every provider
returns a :class:`Completion`: the object validated against ``request.schema`` plus one
:class:`~common.contracts.artifact.ProviderCall` per request it made (retries and re-asks
included), which the caller stores in the artifact's provenance.

The schema may be any pydantic model whose JSON Schema is an object (a stage content, or the
pixel answers of the Vision Module's pointing backend).
"""

from __future__ import annotations

import logging
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from types import TracebackType
from typing import Any, Generic, Literal, TypeVar

import numpy as np
from pydantic import BaseModel

from common.contracts.artifact import Provenance, ProviderCall
from common.contracts.errors import ProviderError
from common.contracts.messages import RoleInfo
from common.lib.providers.images import check_png_image, encode_png, png_size, sha256_hex

log = logging.getLogger(__name__)

T = TypeVar("T", bound=BaseModel)


@dataclass(frozen=True)
class TextPart:
    """A piece of prompt text."""

    text: str


@dataclass(frozen=True, eq=False)
class ImagePart:
    """An image in a message (say what it shows in the text around it).

    Made from PNG bytes, or from an 8-bit camera image (``uint8`` (H, W) or (H, W, 3), row 0
    at the top) that is PNG-encoded on first use of :attr:`png`: a provider that sends no
    images (the heuristic) never pays for the encoding (≈ 120 ms for 640×480).
    """

    source: bytes | np.ndarray

    def __post_init__(self) -> None:
        if isinstance(self.source, np.ndarray):
            check_png_image(self.source)
        else:
            png_size(self.source)  # rejects anything that is not a PNG, naming what it got

    @cached_property
    def png(self) -> bytes:
        """The PNG bytes (encoded now if the part was made from pixels)."""
        if isinstance(self.source, np.ndarray):
            return encode_png(self.source)
        return self.source

    @property
    def sha256(self) -> str:
        """Hex sha256 of the PNG bytes (the reference artifacts store instead of the bytes)."""
        return sha256_hex(self.png)

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        if isinstance(self.source, np.ndarray):
            return int(self.source.shape[1]), int(self.source.shape[0])
        return png_size(self.source)


Part = TextPart | ImagePart


@dataclass(frozen=True)
class Message:
    """One conversational turn: text and images in the order the model should read them."""

    role: Literal["user", "assistant"]
    parts: tuple[Part, ...]

    def text(self) -> str:
        """All text parts joined by blank lines (images left out)."""
        return "\n\n".join(p.text for p in self.parts if isinstance(p, TextPart))

    def images(self) -> tuple[ImagePart, ...]:
        """The image parts, in order."""
        return tuple(p for p in self.parts if isinstance(p, ImagePart))


@dataclass(frozen=True)
class CompletionRequest(Generic[T]):
    """What a role asks its provider for.

    ``role`` names the asking role (``task_decomposer``, ``pointing``…); ``schema`` is the
    pydantic model the answer must validate against; ``context`` holds the structured inputs
    a non-LLM provider works from (LLM providers ignore it; it is never recorded verbatim);
    ``check`` finds what is wrong with an answer that fits the schema but not the request (a
    skill whose steps are not the subtasks asked for): its text is re-asked like a schema
    violation. ``output_tokens`` is what the answer needs at least (its size grows with the
    subtasks or placeholders asked for): a provider's token limit is raised to it.
    """

    role: str
    system: str
    messages: tuple[Message, ...]
    schema: type[T]
    context: dict[str, Any] = field(default_factory=dict)
    check: Callable[[T], str | None] | None = None
    output_tokens: int = 0

    def __post_init__(self) -> None:
        if not self.messages or self.messages[0].role != "user":
            raise ProviderError(f"a {self.role} completion request must start with a user message")

    @property
    def schema_name(self) -> str:
        """The output schema's name, e.g. ``Decomposition``."""
        return self.schema.__name__

    def json_schema(self) -> dict[str, Any]:
        """The JSON Schema of the output (validation mode: what the model must write)."""
        schema = self.schema.model_json_schema()
        if schema.get("type") != "object":
            raise ProviderError(
                f"output schema {self.schema_name} must be a JSON object, got "
                f"{schema.get('type')!r}",
                hint="wrap lists or scalars in a pydantic model with one field",
            )
        return schema

    def images(self) -> tuple[ImagePart, ...]:
        """Every image of every message, in order."""
        return tuple(image for message in self.messages for image in message.images())


@dataclass
class Completion(Generic[T]):
    """A validated answer and the record of every provider call it took."""

    value: T
    provider: str
    model: str
    calls: list[ProviderCall]
    latency_s: float

    @property
    def tokens_in(self) -> int:
        """Input tokens over every call (retries and re-asks included)."""
        return sum(call.tokens_in for call in self.calls)

    @property
    def tokens_out(self) -> int:
        """Output tokens over every call."""
        return sum(call.tokens_out for call in self.calls)

    def provenance(self, producer: str) -> Provenance:
        """The provenance block of the artifact this completion becomes."""
        return Provenance(
            producer=producer,
            provider=self.provider,
            model=self.model,
            latency_s=self.latency_s,
            tokens_in=self.tokens_in,
            tokens_out=self.tokens_out,
            calls=list(self.calls),
        )


class CompletionFailedError(ProviderError):
    """A provider gave up; ``calls`` records every attempt (for logs and the error record)."""

    def __init__(
        self,
        message: str,
        *,
        calls: list[ProviderCall],
        hint: str = "",
        retryable: bool | None = None,
    ) -> None:
        super().__init__(message, hint=hint, retryable=retryable)
        self.calls = calls


class Provider(ABC):
    """One role's source of structured answers (an LLM/VLM API, rules, or a replay)."""

    name: str = "provider"

    def __init__(self, role: str, model: str = "") -> None:
        self.role = role
        self.model = model

    @abstractmethod
    def complete(self, request: CompletionRequest[T]) -> Completion[T]:
        """Answer ``request`` with an object validated against ``request.schema``.

        Raises :class:`~common.contracts.errors.ProviderError` (usually
        :class:`CompletionFailedError`) when no valid answer could be obtained.
        """

    def info(self) -> RoleInfo:
        """Provider and model, as ``gta2 status`` and the health reply show them."""
        return RoleInfo(provider=self.name, model=self.model)

    def close(self) -> None:  # noqa: B027 - most providers hold nothing to release
        """Release network clients; the provider is unusable afterwards."""

    def __enter__(self) -> Provider:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    def check_role(self, request: CompletionRequest[Any]) -> None:
        """A provider is built for one role; a request from another is a programming error."""
        if request.role != self.role:
            raise ProviderError(
                f"{self.name} provider of role {self.role!r} got a request from role "
                f"{request.role!r}",
                hint="build one provider per role (see common.lib.providers.registry)",
            )
