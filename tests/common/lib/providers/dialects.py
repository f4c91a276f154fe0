"""What the provider tests need to know about each wire API, behind one small interface.

The shared behaviour (retries, timeouts, re-asks, recording) is tested once per dialect;
each dialect knows how its server spells a valid answer, a malformed one, an error, and
where the request carries the prompt, the image and the schema.
"""

from __future__ import annotations

import base64
import json
from dataclasses import dataclass
from typing import Any, ClassVar

from common.lib.providers.anthropic_provider import AnthropicProvider, tool_name
from common.lib.providers.gemini_provider import GeminiProvider
from common.lib.providers.openai_provider import OpenAIProvider
from common.lib.providers.retry import ChatProvider, RetryPolicy
from common.runtime.settings import RoleSettings
from tests.common.lib.providers.fake_api import (
    FakeApi,
    Received,
    Scripted,
    anthropic_error,
    anthropic_text_reply,
    anthropic_tool_reply,
    gemini_error,
    gemini_reply,
    openai_error,
    openai_reply,
)


@dataclass(frozen=True)
class Dialect:
    """One wire API: its endpoint, its provider class and its message shapes."""

    name: str
    path: str
    key_variable: str
    provider_class: ClassVar[type[ChatProvider[Any]]]
    base_path: ClassVar[str] = ""
    """What the SDK's ``base_url`` holds beyond the server's address."""

    @property
    def model(self) -> str:
        """The model name the test settings configure."""
        return f"{self.name}-test-model"

    def settings(self, api: FakeApi, **overrides: Any) -> RoleSettings:
        """Role settings pointing at ``api`` with test-sized limits."""
        fields: dict[str, Any] = {
            "provider": self.name,
            "model": self.model,
            "base_url": api.base_url + self.base_path,
            "timeout_s": 0.5,
            "max_retries": 2,
            "max_reasks": 2,
            "backoff_s": 0.01,
            "backoff_max_s": 0.05,
        }
        fields.update(overrides)
        return RoleSettings(**fields)

    def provider(
        self, role: str, config: RoleSettings, policy: RetryPolicy | None = None
    ) -> ChatProvider[Any]:
        return self.provider_class(role, config, policy=policy)  # type: ignore[call-arg]

    def answer(self, value: Any, schema_name: str) -> Scripted:
        """A valid-JSON answer carrying ``value``."""
        return self.raw_text(json.dumps(value))

    def raw_text(self, text: str) -> Scripted:
        """An answer whose payload is exactly ``text`` (used for malformed JSON)."""
        raise NotImplementedError

    def error(self, status: int, kind: str, message: str, **headers: str) -> Scripted:
        raise NotImplementedError

    # --- reading what the SDK sent ------------------------------------------------------
    def sent_key(self, received: Received) -> str:
        """The API key a request carried."""
        return received.headers.get("authorization", "").removeprefix("Bearer ")

    def sent_model(self, received: Received) -> str:
        return received.body["model"]

    def system_text(self, body: dict[str, Any]) -> str:
        return next(m["content"] for m in body["messages"] if m["role"] == "system")

    def turns(self, body: dict[str, Any]) -> list[dict[str, Any]]:
        """The conversation without the system message, as ``{"role", "content"}`` turns
        (``assistant`` for the model's)."""
        return [m for m in body["messages"] if m["role"] != "system"]

    def texts(self, message: dict[str, Any]) -> list[str]:
        content = message["content"]
        if isinstance(content, str):
            return [content]
        texts = []
        for block in content:
            if block.get("type") == "text":
                texts.append(block["text"])
            elif block.get("type") == "tool_result":
                texts.append(block["content"])
        return texts

    def images(self, message: dict[str, Any]) -> list[bytes]:
        """PNG bytes of every image in a message."""
        raise NotImplementedError

    def schema(self, body: dict[str, Any]) -> dict[str, Any]:
        """The output JSON Schema the request carries."""
        raise NotImplementedError

    def sent_max_tokens(self, body: dict[str, Any]) -> int:
        """The answer's token limit the request carries."""
        return body["max_tokens"]


class AnthropicDialect(Dialect):
    provider_class = AnthropicProvider

    def answer(self, value: Any, schema_name: str) -> Scripted:
        return anthropic_tool_reply(value, tool=tool_name(schema_name))

    def raw_text(self, text: str) -> Scripted:
        return anthropic_text_reply(text)

    def error(self, status: int, kind: str, message: str, **headers: str) -> Scripted:
        return anthropic_error(status, kind, message, **headers)

    def sent_key(self, received: Received) -> str:
        # SDK 2.x sends the key as a bearer token; older ones as x-api-key
        return received.headers.get("x-api-key") or super().sent_key(received)

    def system_text(self, body: dict[str, Any]) -> str:
        return body["system"]

    def turns(self, body: dict[str, Any]) -> list[dict[str, Any]]:
        return list(body["messages"])

    def images(self, message: dict[str, Any]) -> list[bytes]:
        found = []
        for block in message["content"]:
            if block.get("type") == "image":
                assert block["source"]["type"] == "base64"
                assert block["source"]["media_type"] == "image/png"
                found.append(base64.b64decode(block["source"]["data"]))
        return found

    def schema(self, body: dict[str, Any]) -> dict[str, Any]:
        (tool,) = body["tools"]
        assert body["tool_choice"] == {"type": "tool", "name": tool["name"]}
        return tool["input_schema"]


class OpenAIDialect(Dialect):
    provider_class = OpenAIProvider
    base_path = "/v1"

    def raw_text(self, text: str) -> Scripted:
        return openai_reply(text)

    def error(self, status: int, kind: str, message: str, **headers: str) -> Scripted:
        return openai_error(status, kind, message, **headers)

    def images(self, message: dict[str, Any]) -> list[bytes]:
        content = message["content"]
        if isinstance(content, str):
            return []
        found = []
        prefix = "data:image/png;base64,"
        for block in content:
            if block.get("type") == "image_url":
                url = block["image_url"]["url"]
                assert url.startswith(prefix)
                found.append(base64.b64decode(url[len(prefix) :]))
        return found

    def schema(self, body: dict[str, Any]) -> dict[str, Any]:
        assert body["response_format"]["type"] == "json_schema"
        return body["response_format"]["json_schema"]["schema"]


class GeminiDialect(Dialect):
    provider_class = GeminiProvider

    def raw_text(self, text: str) -> Scripted:
        return gemini_reply(text)

    def error(self, status: int, kind: str, message: str, **headers: str) -> Scripted:
        return gemini_error(status, kind, message, **headers)

    def sent_key(self, received: Received) -> str:
        return received.headers.get("x-goog-api-key", "")

    def sent_model(self, received: Received) -> str:
        return received.path.removeprefix("/v1beta/models/").removesuffix(":generateContent")

    def system_text(self, body: dict[str, Any]) -> str:
        return "".join(p["text"] for p in body["systemInstruction"]["parts"])

    def turns(self, body: dict[str, Any]) -> list[dict[str, Any]]:
        """Gemini's ``{"role", "parts"}`` turns, read as ``{"role", "content"}``."""
        roles = {"user": "user", "model": "assistant"}
        return [{"role": roles[t["role"]], "content": t["parts"]} for t in body["contents"]]

    def texts(self, message: dict[str, Any]) -> list[str]:
        return [p["text"] for p in message["content"] if "text" in p]

    def images(self, message: dict[str, Any]) -> list[bytes]:
        found = []
        for part in message["content"]:
            blob = part.get("inlineData") or part.get("inline_data")
            if blob is not None:
                assert blob.get("mimeType", blob.get("mime_type")) == "image/png"
                # the SDK sends bytes in the URL-safe alphabet, which the API accepts
                found.append(base64.urlsafe_b64decode(blob["data"]))
        return found

    def sent_max_tokens(self, body: dict[str, Any]) -> int:
        return body["generationConfig"]["maxOutputTokens"]

    def schema(self, body: dict[str, Any]) -> dict[str, Any]:
        config = body["generationConfig"]
        assert config["responseMimeType"] == "application/json"
        return config["responseJsonSchema"]


ANTHROPIC = AnthropicDialect("anthropic", "/v1/messages", "ANTHROPIC_API_KEY")
OPENAI = OpenAIDialect("openai", "/v1/chat/completions", "OPENAI_API_KEY")
GEMINI = GeminiDialect(
    "gemini", "/v1beta/models/gemini-test-model:generateContent", "GEMINI_API_KEY"
)
DIALECTS = (ANTHROPIC, OPENAI, GEMINI)
