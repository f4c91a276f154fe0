"""What the provider tests need to know about each wire API, behind one small interface.

The shared behaviour (retries, timeouts, re-asks, recording) is tested once per dialect;
each dialect knows how its server spells a valid answer, a malformed one, an error, and
where the request carries the prompt, the image and the schema.
"""

from __future__ import annotations

import base64
import json
from dataclasses import dataclass
from typing import Any

from common.lib.providers.anthropic_provider import AnthropicProvider, tool_name
from common.lib.providers.openai_provider import OpenAIProvider
from common.lib.providers.retry import ChatProvider, RetryPolicy
from common.runtime.settings import RoleSettings
from tests.common.lib.providers.fake_api import (
    FakeApi,
    Scripted,
    anthropic_error,
    anthropic_text_reply,
    anthropic_tool_reply,
    openai_error,
    openai_reply,
)


@dataclass(frozen=True)
class Dialect:
    """One wire API: its endpoint, its provider class and its message shapes."""

    name: str
    path: str
    key_variable: str

    def settings(self, api: FakeApi, **overrides: Any) -> RoleSettings:
        """Role settings pointing at ``api`` with test-sized limits."""
        base_url = api.base_url if self.name == "anthropic" else api.base_url + "/v1"
        fields: dict[str, Any] = {
            "provider": self.name,
            "model": f"{self.name}-test-model",
            "base_url": base_url,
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
        cls = AnthropicProvider if self.name == "anthropic" else OpenAIProvider
        return cls(role, config, policy=policy)

    def answer(self, value: Any, schema_name: str) -> Scripted:
        """A valid-JSON answer carrying ``value``."""
        if self.name == "anthropic":
            return anthropic_tool_reply(value, tool=tool_name(schema_name))
        return openai_reply(json.dumps(value))

    def raw_text(self, text: str) -> Scripted:
        """An answer whose payload is exactly ``text`` (used for malformed JSON)."""
        if self.name == "anthropic":
            return anthropic_text_reply(text)
        return openai_reply(text)

    def error(self, status: int, kind: str, message: str, **headers: str) -> Scripted:
        maker = anthropic_error if self.name == "anthropic" else openai_error
        return maker(status, kind, message, **headers)

    # --- reading what the SDK sent ------------------------------------------------------
    def system_text(self, body: dict[str, Any]) -> str:
        if self.name == "anthropic":
            return body["system"]
        return next(m["content"] for m in body["messages"] if m["role"] == "system")

    def turns(self, body: dict[str, Any]) -> list[dict[str, Any]]:
        """The conversation without the system message."""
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
        content = message["content"]
        if isinstance(content, str):
            return []
        found = []
        for block in content:
            if self.name == "anthropic" and block.get("type") == "image":
                assert block["source"]["type"] == "base64"
                assert block["source"]["media_type"] == "image/png"
                found.append(base64.b64decode(block["source"]["data"]))
            if self.name == "openai" and block.get("type") == "image_url":
                url = block["image_url"]["url"]
                prefix = "data:image/png;base64,"
                assert url.startswith(prefix)
                found.append(base64.b64decode(url[len(prefix) :]))
        return found

    def schema(self, body: dict[str, Any]) -> dict[str, Any]:
        """The output JSON Schema the request carries."""
        if self.name == "anthropic":
            (tool,) = body["tools"]
            assert body["tool_choice"] == {"type": "tool", "name": tool["name"]}
            return tool["input_schema"]
        assert body["response_format"]["type"] == "json_schema"
        return body["response_format"]["json_schema"]["schema"]


ANTHROPIC = Dialect("anthropic", "/v1/messages", "ANTHROPIC_API_KEY")
OPENAI = Dialect("openai", "/v1/chat/completions", "OPENAI_API_KEY")
DIALECTS = (ANTHROPIC, OPENAI)
