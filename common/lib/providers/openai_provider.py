"""Any OpenAI-compatible Chat Completions server through the official ``openai`` SDK.

Hosted OpenAI, vLLM, Ollama and the llama.cpp server all take
``response_format={"type": "json_schema", "json_schema": {"name", "schema"}}`` and images as
``image_url`` parts with a ``data:image/png;base64,…`` URL. ``strict`` is off: pydantic's
schemas have optional fields with defaults, which strict mode rejects; the answer is validated
here instead, and re-asked with the validation error when it does not fit.

The token limit is sent as ``max_completion_tokens`` to hosted OpenAI (no ``base_url``) and
as ``max_tokens`` to other servers, which is the field they all understand.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import openai

from common.lib.providers.base import CompletionRequest, ImagePart, Message
from common.lib.providers.images import data_url
from common.lib.providers.retry import (
    ChatProvider,
    Reply,
    RetryPolicy,
    SdkErrors,
    TransientError,
    send_json,
)
from common.runtime.settings import RoleSettings

OPENAI_ERRORS = SdkErrors(openai.APITimeoutError, openai.APIConnectionError, openai.APIStatusError)

log = logging.getLogger(__name__)

DEFAULT_KEY_VARIABLE = "OPENAI_API_KEY"


def _content(message: Message) -> str | list[dict[str, Any]]:
    if not message.images():
        return message.text()
    parts: list[dict[str, Any]] = []
    for part in message.parts:
        if isinstance(part, ImagePart):
            parts.append({"type": "image_url", "image_url": {"url": data_url(part.png)}})
        elif part.text.strip():
            parts.append({"type": "text", "text": part.text})
    return parts


@dataclass
class OpenAIConversation:
    """The state of one completion: the response format and the messages so far."""

    response_format: dict[str, Any]
    messages: list[dict[str, Any]]
    max_tokens: int


def parse_reply(body: Any, max_tokens: int) -> Reply:
    """Find the model's answer in a Chat Completions response body."""
    if not isinstance(body, dict):
        raise TransientError(f"response body is not a JSON object: {str(body)[:200]!r}")
    usage = body.get("usage") or {}
    reply = Reply(
        raw=body,
        tokens_in=int(usage.get("prompt_tokens") or 0),
        tokens_out=int(usage.get("completion_tokens") or 0),
    )
    choices = body.get("choices") or []
    choice = choices[0] if choices and isinstance(choices[0], dict) else {}
    message = choice.get("message") or {}
    content = message.get("content")
    if isinstance(content, list):  # some servers answer with content parts
        content = "".join(str(p.get("text", "")) for p in content if isinstance(p, dict))
    text = content if isinstance(content, str) else ""
    reply.extra["text"] = text
    if message.get("refusal"):
        reply.problem = f"the model refused: {message['refusal']}"
    elif not text.strip():
        reply.problem = "the answer is empty"
    else:
        reply.candidate = reply.parse_text(text)
    if reply.problem and choice.get("finish_reason") == "length":
        reply.problem += f" (the answer was cut off at the token limit {max_tokens})"
    return reply


class OpenAIProvider(ChatProvider[OpenAIConversation]):
    """A role answered by a model behind an OpenAI-compatible ``/chat/completions``."""

    name = "openai"
    default_key_variable = DEFAULT_KEY_VARIABLE

    def __init__(self, role: str, config: RoleSettings, *, policy: RetryPolicy | None = None):
        super().__init__(role, config, policy)
        self.temperature = config.temperature
        self.hosted = config.base_url is None
        self.connect(openai.OpenAI, config)

    def start(self, request: CompletionRequest[Any]) -> OpenAIConversation:
        messages: list[dict[str, Any]] = []
        if request.system.strip():
            messages.append({"role": "system", "content": request.system})
        messages.extend({"role": m.role, "content": _content(m)} for m in request.messages)
        response_format = {
            "type": "json_schema",
            "json_schema": {
                "name": request.schema_name,
                "schema": request.json_schema(),
                "strict": False,
            },
        }
        return OpenAIConversation(
            response_format=response_format,
            messages=messages,
            max_tokens=self.token_limit(request),
        )

    def request_body(self, conversation: OpenAIConversation) -> dict[str, Any]:
        limit = "max_completion_tokens" if self.hosted else "max_tokens"
        return {
            "model": self.model,
            "messages": conversation.messages,
            "response_format": conversation.response_format,
            "temperature": self.temperature,
            limit: conversation.max_tokens,
        }

    def send(self, conversation: OpenAIConversation) -> Reply:
        body = self.request_body(conversation)
        payload = send_json(
            lambda: self._client.chat.completions.with_raw_response.create(**body),
            OPENAI_ERRORS,
            timeout_s=self.timeout_s,
            key_variable=self.key_variable,
        )
        return parse_reply(payload, conversation.max_tokens)

    def reask(self, conversation: OpenAIConversation, reply: Reply, text: str) -> None:
        said = reply.extra.get("text") or "(empty answer)"
        conversation.messages.append({"role": "assistant", "content": said})
        conversation.messages.append({"role": "user", "content": text})
