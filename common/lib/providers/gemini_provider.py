"""The Gemini API (``generateContent``) through the official ``google-genai`` SDK.

The output schema goes as ``responseJsonSchema`` with ``responseMimeType`` set to
``application/json``, which is how Gemini is forced to answer in one JSON object; images go
as ``inlineData`` PNG parts and the system prompt as ``systemInstruction``. The SDK's own
retries are off (``HttpRetryOptions(attempts=1)``): :mod:`common.lib.providers.retry` retries
and records every attempt, as for the other network providers. The raw response body is kept
(``should_return_http_response``), so the recorded call holds what the server sent.

A re-ask appends the model's answer as a ``model`` turn and the correction as a ``user`` turn.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from typing import Any

import httpx
from google import genai
from google.genai import errors as genai_errors
from google.genai import types as genai_types

from common.lib.providers.base import CompletionRequest, ImagePart, Message
from common.lib.providers.images import PNG_MEDIA_TYPE, base64_text
from common.lib.providers.retry import (
    ChatProvider,
    Reply,
    RetryPolicy,
    TransientError,
    http_failure,
)
from common.runtime.settings import RoleSettings

log = logging.getLogger(__name__)

DEFAULT_KEY_VARIABLE = "GEMINI_API_KEY"
JSON_MEDIA_TYPE = "application/json"

_TIMEOUTS = (httpx.TimeoutException,)
_CONNECTION_FAILURES = (httpx.ConnectError, httpx.RemoteProtocolError)


def _parts(message: Message) -> list[dict[str, Any]]:
    """Our message parts as Gemini REST parts (empty text is dropped)."""
    parts: list[dict[str, Any]] = []
    for part in message.parts:
        if isinstance(part, ImagePart):
            blob = {"mimeType": PNG_MEDIA_TYPE, "data": base64_text(part.png)}
            parts.append({"inlineData": blob})
        elif part.text.strip():
            parts.append({"text": part.text})
    return parts


def _sdk_part(part: dict[str, Any], images: dict[str, bytes]) -> genai_types.Part:
    if "inlineData" in part:
        blob = part["inlineData"]
        return genai_types.Part.from_bytes(data=images[blob["data"]], mime_type=blob["mimeType"])
    return genai_types.Part.from_text(text=part["text"])


@dataclass
class GeminiConversation:
    """One completion's state: the system text, the schema, the turns (REST form), the PNG
    bytes behind each base64 payload in them, and the answer's token limit."""

    system: str
    schema: dict[str, Any]
    contents: list[dict[str, Any]]
    images: dict[str, bytes]
    max_tokens: int


def parse_reply(body: Any, max_tokens: int) -> Reply:
    """Find the model's answer in a ``generateContent`` response body."""
    if not isinstance(body, dict):
        raise TransientError(f"response body is not a JSON object: {str(body)[:200]!r}")
    usage = body.get("usageMetadata") or {}
    reply = Reply(
        raw=body,
        tokens_in=int(usage.get("promptTokenCount") or 0),
        tokens_out=int(usage.get("candidatesTokenCount") or 0)
        + int(usage.get("thoughtsTokenCount") or 0),
    )
    candidates = [c for c in body.get("candidates") or [] if isinstance(c, dict)]
    candidate = candidates[0] if candidates else {}
    parts = (candidate.get("content") or {}).get("parts") or []
    text = "".join(
        str(p.get("text", "")) for p in parts if isinstance(p, dict) and not p.get("thought")
    )
    reply.extra["text"] = text
    finish = candidate.get("finishReason")
    blocked = (body.get("promptFeedback") or {}).get("blockReason")
    if blocked:
        reply.problem = f"the prompt was blocked: {blocked}"
    elif not text.strip():
        reply.problem = "the answer is empty" + (f" (finish reason {finish})" if finish else "")
    else:
        reply.candidate = reply.parse_text(text)
    if reply.problem and finish == "MAX_TOKENS":
        reply.problem += f" (the answer was cut off at the token limit {max_tokens})"
    return reply


class GeminiProvider(ChatProvider[GeminiConversation]):
    """A role answered by a Gemini model over the Gemini API."""

    name = "gemini"
    default_key_variable = DEFAULT_KEY_VARIABLE

    def __init__(self, role: str, config: RoleSettings, *, policy: RetryPolicy | None = None):
        super().__init__(role, config, policy)
        self.temperature = config.temperature
        options = genai_types.HttpOptions(
            base_url=config.base_url,
            timeout=round(config.timeout_s * 1000),
            retry_options=genai_types.HttpRetryOptions(attempts=1),
        )
        self._client = genai.Client(api_key=self.api_key, http_options=options)

    def start(self, request: CompletionRequest[Any]) -> GeminiConversation:
        images = {base64_text(image.png): image.png for image in request.images()}
        contents = [
            {"role": "model" if m.role == "assistant" else "user", "parts": _parts(m)}
            for m in request.messages
        ]
        return GeminiConversation(
            request.system, request.json_schema(), contents, images, self.token_limit(request)
        )

    def _generation_config(self, conversation: GeminiConversation) -> dict[str, Any]:
        return {
            "responseMimeType": JSON_MEDIA_TYPE,
            "responseJsonSchema": conversation.schema,
            "maxOutputTokens": conversation.max_tokens,
            "temperature": self.temperature,
        }

    def request_body(self, conversation: GeminiConversation) -> dict[str, Any]:
        """The REST body; the model is named by the URL (``models/<model>:generateContent``)."""
        body: dict[str, Any] = {
            "contents": conversation.contents,
            "generationConfig": self._generation_config(conversation),
        }
        if conversation.system.strip():
            body["systemInstruction"] = {"parts": [{"text": conversation.system}]}
        return body

    def send(self, conversation: GeminiConversation) -> Reply:
        contents = [
            genai_types.Content(
                role=turn["role"],
                parts=[_sdk_part(p, conversation.images) for p in turn["parts"]],
            )
            for turn in conversation.contents
        ]
        config = genai_types.GenerateContentConfig(
            system_instruction=conversation.system if conversation.system.strip() else None,
            response_mime_type=JSON_MEDIA_TYPE,
            response_json_schema=conversation.schema,
            max_output_tokens=conversation.max_tokens,
            temperature=self.temperature,
            should_return_http_response=True,
        )
        try:
            response = self._client.models.generate_content(
                model=self.model, contents=contents, config=config
            )
        except _TIMEOUTS as exc:
            raise TransientError(f"timed out after {self.timeout_s:g} s") from exc
        except _CONNECTION_FAILURES as exc:
            raise TransientError(f"connection failed: {exc}") from exc
        except genai_errors.APIError as exc:
            headers = getattr(exc.response, "headers", None) or {}
            raise http_failure(
                exc.code or 0,
                exc.details,
                headers.get("retry-after"),
                auth_hint=f"check the API key in {self.key_variable}",
            ) from exc
        raw = response.sdk_http_response.body if response.sdk_http_response else None
        try:
            payload = json.loads(raw or "")
        except json.JSONDecodeError as exc:
            raise TransientError(f"response body is not JSON: {str(raw)[:200]!r}") from exc
        return parse_reply(payload, conversation.max_tokens)

    def reask(self, conversation: GeminiConversation, reply: Reply, text: str) -> None:
        said = reply.extra.get("text") or "(empty answer)"
        conversation.contents.append({"role": "model", "parts": [{"text": said}]})
        conversation.contents.append({"role": "user", "parts": [{"text": text}]})
