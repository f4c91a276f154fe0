"""The Anthropic Messages API through the official SDK, with forced tool use.

The output schema becomes the ``input_schema`` of one tool, ``submit_<schema>``, and
``tool_choice`` forces the model to call it, so the answer arrives as a JSON object in a
``tool_use`` block. Images go as base64 PNG ``image`` blocks. The SDK's own retries are off:
:mod:`common.lib.providers.retry` retries and records every attempt. A schema violation is
answered with a ``tool_result`` marked ``is_error`` that carries the validation error, which is
how the API expects a failed tool call to be reported.

SDK 2.20's ``messages.create`` takes no ``temperature``; ``RoleSettings.temperature`` is not
sent to Anthropic (the model's default applies).
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass
from typing import Any

import anthropic

from common.lib.providers.base import CompletionRequest, ImagePart, Message, Part
from common.lib.providers.images import PNG_MEDIA_TYPE, base64_text
from common.lib.providers.retry import (
    ChatProvider,
    Reply,
    RetryPolicy,
    SdkErrors,
    TransientError,
    send_json,
)
from common.runtime.settings import RoleSettings

ANTHROPIC_ERRORS = SdkErrors(
    anthropic.APITimeoutError, anthropic.APIConnectionError, anthropic.APIStatusError
)

log = logging.getLogger(__name__)

DEFAULT_KEY_VARIABLE = "ANTHROPIC_API_KEY"


def tool_name(schema_name: str) -> str:
    """``ParameterAssignment`` → ``submit_parameter_assignment`` (a valid tool name)."""
    snake = re.sub(r"(?<!^)(?=[A-Z])", "_", schema_name).lower()
    return "submit_" + re.sub(r"[^a-z0-9_]", "_", snake)[:56]


def content_blocks(parts: tuple[Part, ...]) -> list[dict[str, Any]]:
    """Our message parts as Messages API content blocks (empty text is dropped)."""
    blocks: list[dict[str, Any]] = []
    for part in parts:
        if isinstance(part, ImagePart):
            source = {"type": "base64", "media_type": PNG_MEDIA_TYPE, "data": base64_text(part.png)}
            blocks.append({"type": "image", "source": source})
        elif part.text.strip():
            blocks.append({"type": "text", "text": part.text})
    return blocks


def _message(message: Message) -> dict[str, Any]:
    return {"role": message.role, "content": content_blocks(message.parts)}


@dataclass
class AnthropicConversation:
    """The state of one completion: system text, the tool, the messages so far."""

    system: str
    tool: dict[str, Any]
    messages: list[dict[str, Any]]
    max_tokens: int


def _tokens(body: dict[str, Any]) -> tuple[int, int]:
    usage = body.get("usage") or {}
    tokens_in = sum(
        int(usage.get(key) or 0)
        for key in ("input_tokens", "cache_creation_input_tokens", "cache_read_input_tokens")
    )
    return tokens_in, int(usage.get("output_tokens") or 0)


def parse_reply(body: Any, tool: str, max_tokens: int) -> Reply:
    """Find the model's answer in a Messages API response body."""
    if not isinstance(body, dict):
        raise TransientError(f"response body is not a JSON object: {str(body)[:200]!r}")
    tokens_in, tokens_out = _tokens(body)
    reply = Reply(raw=body, tokens_in=tokens_in, tokens_out=tokens_out)
    blocks = [b for b in body.get("content") or [] if isinstance(b, dict)]
    uses = [b for b in blocks if b.get("type") == "tool_use"]
    text = "\n".join(str(b.get("text", "")) for b in blocks if b.get("type") == "text").strip()
    reply.extra["text"] = text
    if uses:
        use = next((b for b in uses if b.get("name") == tool), uses[0])
        reply.extra["tool_use"] = use
        answer = use.get("input")
        if isinstance(answer, str):
            answer = reply.parse_text(answer)
        if isinstance(answer, dict):
            reply.candidate = answer
        elif reply.problem is None:
            reply.problem = f"the {tool} input is not a JSON object (got {answer!r:.80})"
    elif text:
        reply.candidate = reply.parse_text(text)
    else:
        reply.problem = f"the answer holds no {tool} tool call and no text"
    if reply.problem and body.get("stop_reason") == "max_tokens":
        reply.problem += f" (the answer was cut off at max_tokens={max_tokens})"
    return reply


class AnthropicProvider(ChatProvider[AnthropicConversation]):
    """A role answered by a Claude model over the Messages API."""

    name = "anthropic"
    default_key_variable = DEFAULT_KEY_VARIABLE

    def __init__(self, role: str, config: RoleSettings, *, policy: RetryPolicy | None = None):
        super().__init__(role, config, policy)
        self.connect(anthropic.Anthropic, config)

    def start(self, request: CompletionRequest[Any]) -> AnthropicConversation:
        name = tool_name(request.schema_name)
        summary = (request.schema.__doc__ or "").strip().split("\n")[0]
        tool = {
            "name": name,
            "description": f"Submit your answer: one {request.schema_name} object. {summary}",
            "input_schema": request.json_schema(),
        }
        return AnthropicConversation(
            system=request.system,
            tool=tool,
            messages=[_message(m) for m in request.messages],
            max_tokens=self.token_limit(request),
        )

    def request_body(self, conversation: AnthropicConversation) -> dict[str, Any]:
        body: dict[str, Any] = {
            "model": self.model,
            "max_tokens": conversation.max_tokens,
            "messages": conversation.messages,
            "tools": [conversation.tool],
            "tool_choice": {"type": "tool", "name": conversation.tool["name"]},
        }
        if conversation.system.strip():
            body["system"] = conversation.system
        return body

    def send(self, conversation: AnthropicConversation) -> Reply:
        body = self.request_body(conversation)
        payload = send_json(
            lambda: self._client.messages.with_raw_response.create(**body),
            ANTHROPIC_ERRORS,
            timeout_s=self.timeout_s,
            key_variable=self.key_variable,
        )
        return parse_reply(payload, conversation.tool["name"], conversation.max_tokens)

    def reask(self, conversation: AnthropicConversation, reply: Reply, text: str) -> None:
        use = reply.extra.get("tool_use")
        said = reply.extra.get("text", "")
        if isinstance(use, dict) and isinstance(use.get("input"), dict):
            assistant = [{"type": "text", "text": said}] if said else []
            use_id = use.get("id")
            assistant.append(
                {"type": "tool_use", "id": use_id, "name": use["name"], "input": use["input"]}
            )
            result = {"type": "tool_result", "tool_use_id": use_id, "is_error": True}
            correction = [{**result, "content": text}]
        else:
            echoed = said or str((use or {}).get("input") or "") or "(empty answer)"
            assistant = [{"type": "text", "text": echoed}]
            correction = [{"type": "text", "text": text}]
        conversation.messages.append({"role": "assistant", "content": assistant})
        conversation.messages.append({"role": "user", "content": correction})
