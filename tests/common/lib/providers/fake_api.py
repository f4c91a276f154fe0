"""Local HTTP servers that speak the Anthropic Messages and OpenAI Chat Completions APIs.

A :class:`FakeApi` answers every POST from a script of :class:`Scripted` responses and
records what it received (path, headers, JSON body), so tests assert on what the real SDK
sent. A stalled response waits on an event (released at close), so a client timeout is
exercised without sleeping in the test.
"""

from __future__ import annotations

import json
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

STALL_LIMIT_S = 10.0


@dataclass
class Scripted:
    """One response: status, body (dict → JSON, str → raw text), headers, or a stall."""

    status: int = 200
    body: Any = None
    headers: dict[str, str] = field(default_factory=dict)
    stall: bool = False


@dataclass
class Received:
    """One request as the server saw it."""

    path: str
    headers: dict[str, str]
    body: Any


Responder = Callable[[Received], Scripted]
"""Answers one request (the alternative to a fixed script: a reply chosen by its content)."""


class FakeApi:
    """A threaded HTTP server on 127.0.0.1 answering POSTs from a script, or from a
    ``responder`` that chooses each reply from the request."""

    def __init__(self, path: str, responder: Responder | None = None, port: int = 0) -> None:
        self.path = path
        self.responder = responder
        self.script: deque[Scripted] = deque()
        self.received: list[Received] = []
        self.released = threading.Event()
        self._lock = threading.Lock()
        self._server = ThreadingHTTPServer(("127.0.0.1", port), self._handler_class())
        self._server.daemon_threads = True
        self._thread = threading.Thread(
            target=self._server.serve_forever, kwargs={"poll_interval": 0.02}, daemon=True
        )

    @property
    def base_url(self) -> str:
        """``http://127.0.0.1:<port>``."""
        host, port = self._server.server_address[:2]
        return f"http://{host}:{port}"

    def enqueue(self, *responses: Scripted) -> None:
        """Append responses to the script."""
        with self._lock:
            self.script.extend(responses)

    def forget(self) -> None:
        """Drop the script and what was received so far."""
        with self._lock:
            self.script.clear()
            self.received.clear()

    def bodies(self) -> list[Any]:
        """The JSON bodies received so far, in order."""
        with self._lock:
            return [r.body for r in self.received]

    def __enter__(self) -> FakeApi:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Release stalled responses and stop serving."""
        self.released.set()
        self._server.shutdown()
        self._server.server_close()
        self._thread.join(timeout=5)

    def _next(self, received: Received) -> Scripted:
        with self._lock:
            self.received.append(received)
            if received.path != self.path:
                return Scripted(404, {"error": {"type": "not_found", "message": received.path}})
            if self.responder is not None:
                return self.responder(received)
            if not self.script:
                return Scripted(418, {"error": {"type": "fake", "message": "script exhausted"}})
            return self.script.popleft()

    def _handler_class(self) -> type[BaseHTTPRequestHandler]:
        api = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"
            disable_nagle_algorithm = True

            def do_POST(self) -> None:
                length = int(self.headers.get("content-length") or 0)
                raw = self.rfile.read(length)
                try:
                    body: Any = json.loads(raw)
                except json.JSONDecodeError:
                    body = raw.decode("utf-8", "replace")
                headers = {k.lower(): v for k, v in self.headers.items()}
                scripted = api._next(Received(self.path, headers, body))
                if scripted.stall:
                    api.released.wait(STALL_LIMIT_S)
                payload = (
                    scripted.body if isinstance(scripted.body, str) else json.dumps(scripted.body)
                ).encode()
                try:
                    self.send_response(scripted.status)
                    self.send_header("content-type", "application/json")
                    self.send_header("content-length", str(len(payload)))
                    for name, value in scripted.headers.items():
                        self.send_header(name, value)
                    self.end_headers()
                    self.wfile.write(payload)
                except (BrokenPipeError, ConnectionResetError):
                    pass  # the client timed out and left

            def log_message(self, format: str, *args: Any) -> None:
                pass

        return Handler


# ------------------------------------------------------------------------------------------
# Response bodies


def _anthropic_message(block: dict[str, Any], stop: str, tokens: tuple[int, int]) -> Scripted:
    """A Messages API answer holding one content block."""
    return Scripted(
        body={
            "id": "msg_fake",
            "type": "message",
            "role": "assistant",
            "model": "claude-fake",
            "content": [block],
            "stop_reason": stop,
            "stop_sequence": None,
            "usage": {"input_tokens": tokens[0], "output_tokens": tokens[1]},
        }
    )


def anthropic_tool_reply(
    answer: Any, *, tool: str, tokens: tuple[int, int] = (120, 30), stop: str = "tool_use"
) -> Scripted:
    """A Messages API answer calling ``tool`` with ``answer`` as its input."""
    block = {"type": "tool_use", "id": "toolu_fake1", "name": tool, "input": answer}
    return _anthropic_message(block, stop, tokens)


def anthropic_text_reply(text: str, *, tokens: tuple[int, int] = (120, 30)) -> Scripted:
    """A Messages API answer in plain text (no tool call)."""
    return _anthropic_message({"type": "text", "text": text}, "end_turn", tokens)


def anthropic_error(status: int, kind: str, message: str, **headers: str) -> Scripted:
    """A Messages API error response."""
    body = {"type": "error", "error": {"type": kind, "message": message}}
    return Scripted(status, body, {k.replace("_", "-"): v for k, v in headers.items()})


def openai_reply(content: str, *, tokens: tuple[int, int] = (140, 40)) -> Scripted:
    """A Chat Completions answer with ``content`` as the assistant message."""
    return Scripted(
        body={
            "id": "chatcmpl-fake",
            "object": "chat.completion",
            "created": 1,
            "model": "gpt-fake",
            "choices": [
                {
                    "index": 0,
                    "message": {"role": "assistant", "content": content},
                    "finish_reason": "stop",
                }
            ],
            "usage": {
                "prompt_tokens": tokens[0],
                "completion_tokens": tokens[1],
                "total_tokens": sum(tokens),
            },
        }
    )


def openai_error(status: int, kind: str, message: str, **headers: str) -> Scripted:
    """A Chat Completions error response."""
    body = {"error": {"type": kind, "message": message, "code": None, "param": None}}
    return Scripted(status, body, {k.replace("_", "-"): v for k, v in headers.items()})


GEMINI_STATUS = {400: "INVALID_ARGUMENT", 401: "UNAUTHENTICATED", 403: "PERMISSION_DENIED"}
"""Google's status names of a few HTTP codes (others are sent as ``UNAVAILABLE``)."""


def gemini_reply(
    text: str, *, tokens: tuple[int, int] = (160, 50), finish: str = "STOP"
) -> Scripted:
    """A ``generateContent`` answer whose one candidate says ``text``."""
    return Scripted(
        body={
            "candidates": [
                {
                    "content": {"role": "model", "parts": [{"text": text}]},
                    "finishReason": finish,
                    "index": 0,
                }
            ],
            "usageMetadata": {
                "promptTokenCount": tokens[0],
                "candidatesTokenCount": tokens[1],
                "totalTokenCount": sum(tokens),
            },
            "modelVersion": "gemini-fake",
        }
    )


def gemini_error(status: int, kind: str, message: str, **headers: str) -> Scripted:
    """A Gemini API error response (``kind`` is carried in the message: Google's errors name
    a status, not a type)."""
    body = {
        "error": {
            "code": status,
            "message": f"{kind}: {message}",
            "status": GEMINI_STATUS.get(status, "UNAVAILABLE"),
        }
    }
    return Scripted(status, body, {k.replace("_", "-"): v for k, v in headers.items()})
