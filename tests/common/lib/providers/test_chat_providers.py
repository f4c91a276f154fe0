"""The Anthropic, OpenAI and Gemini providers through their real SDKs against local HTTP servers.

Each test runs once per wire API (see ``dialects.py``): the server is a real
``http.server`` on loopback and every assertion is on what it received or on what the
provider returned and recorded.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from pydantic import BaseModel, Field

from common.contracts.errors import ConfigError, ProviderError
from common.contracts.skill import Decomposition
from common.lib.providers.base import CompletionFailedError, CompletionRequest, ImagePart, Message
from common.lib.providers.base import TextPart as Text
from common.lib.providers.images import encode_png, sha256_hex
from common.lib.providers.retry import RetryPolicy
from tests.common.lib.providers.fake_api import Scripted

ROLE = "task_decomposer"
INSTRUCTION = "Put the ball into the basket"
SYSTEM = "You are the Task Decomposer of a robot. Reply with a Decomposition."
GOOD = {
    "subtasks": [
        {"name": "approach_ball", "description": "Move the open gripper above the ball."},
        {"name": "grasp_ball", "description": "Close the gripper on the ball."},
    ],
    "rationale": "pick, then place",
}


def scene_png() -> bytes:
    rng = np.random.default_rng(7)
    return encode_png(rng.integers(0, 255, (24, 32, 3), dtype=np.uint8))


def request(png: bytes) -> CompletionRequest[Decomposition]:
    user = Message(
        "user", (Text(f"Instruction: {INSTRUCTION}"), ImagePart(png), Text("Decompose it."))
    )
    return CompletionRequest(role=ROLE, system=SYSTEM, messages=(user,), schema=Decomposition)


def test_sdk_sends_image_schema_and_prompt(dialect, api):
    png = scene_png()
    api.enqueue(dialect.answer(GOOD, "Decomposition"))
    with dialect.provider(ROLE, dialect.settings(api)) as provider:
        completion = provider.complete(request(png))

    assert completion.value == Decomposition.model_validate(GOOD)
    (received,) = api.received
    assert received.path == dialect.path
    assert dialect.sent_key(received) == "sk-test-key"
    body = received.body
    assert dialect.sent_model(received) == dialect.model
    assert dialect.system_text(body) == SYSTEM
    (user,) = dialect.turns(body)
    assert dialect.images(user) == [png]
    assert any(INSTRUCTION in text for text in dialect.texts(user))
    assert dialect.schema(body) == Decomposition.model_json_schema()


def test_call_is_recorded_without_image_bytes(dialect, api):
    png = scene_png()
    reply = dialect.answer(GOOD, "Decomposition")
    api.enqueue(reply)
    with dialect.provider(ROLE, dialect.settings(api)) as provider:
        completion = provider.complete(request(png))

    (call,) = completion.calls
    assert (call.provider, call.model, call.role) == (dialect.name, provider.model, ROLE)
    assert call.error is None and call.attempt == 1
    assert call.output == GOOD
    assert call.tokens_in > 0 and call.tokens_out > 0
    assert completion.tokens_in == call.tokens_in
    assert 0 < call.latency_s <= completion.latency_s
    recorded = json.dumps(call.request)
    assert sha256_hex(png) in recorded
    sent = json.dumps(api.received[0].body)
    assert len(recorded) < len(sent) - 100  # the base64 image is gone
    assert INSTRUCTION in recorded
    assert call.response == reply.body  # the raw response body, as the server sent it
    provenance = completion.provenance("agents/test")
    assert provenance.provider == dialect.name and provenance.calls == completion.calls


@pytest.mark.parametrize("status", [429, 500, 503, 529])
def test_transient_status_is_retried(dialect, api, status):
    api.enqueue(dialect.error(status, "rate_limit_error", "slow down", retry_after="0"))
    api.enqueue(dialect.answer(GOOD, "Decomposition"))
    with dialect.provider(ROLE, dialect.settings(api)) as provider:
        completion = provider.complete(request(scene_png()))

    assert completion.value.subtasks[0].name == "approach_ball"
    assert len(api.received) == 2
    first, second = completion.calls
    assert first.error is not None and f"HTTP {status}" in first.error
    assert first.response["status"] == status and first.output is None
    assert (second.error, second.attempt) == (None, 2)


def test_backoff_between_retries_grows_and_follows_retry_after(dialect, api):
    delays: list[float] = []
    policy = RetryPolicy(max_retries=3, backoff_s=0.2, backoff_max_s=1.0, sleep=delays.append)
    api.enqueue(
        dialect.error(529, "overloaded_error", "Overloaded"),
        dialect.error(500, "api_error", "oops"),
        dialect.error(429, "rate_limit_error", "slow down", retry_after="0.7"),
        dialect.answer(GOOD, "Decomposition"),
    )
    with dialect.provider(ROLE, dialect.settings(api), policy) as provider:
        provider.complete(request(scene_png()))

    assert len(api.received) == 4 and len(delays) == 3
    assert 0.1 <= delays[0] <= 0.2 and 0.2 <= delays[1] <= 0.4
    assert delays[2] == 0.7


def test_sdk_does_not_retry_on_its_own(dialect, api):
    api.enqueue(*[dialect.error(429, "rate_limit_error", "slow down")] * 3)
    config = dialect.settings(api, max_retries=1)
    with dialect.provider(ROLE, config) as provider, pytest.raises(ProviderError) as caught:
        provider.complete(request(scene_png()))

    assert len(api.received) == 2  # one try + one retry of ours; the SDK added none
    assert "HTTP 429" in str(caught.value) and caught.value.retryable
    assert isinstance(caught.value, CompletionFailedError) and len(caught.value.calls) == 2


def test_timeout_is_retried_then_succeeds(dialect, api):
    api.enqueue(Scripted(stall=True), dialect.answer(GOOD, "Decomposition"))
    with dialect.provider(ROLE, dialect.settings(api)) as provider:
        completion = provider.complete(request(scene_png()))

    assert completion.value == Decomposition.model_validate(GOOD)
    assert "timed out after 0.5 s" in completion.calls[0].error
    assert completion.calls[0].latency_s >= 0.45


def test_timeout_is_reported_after_the_retry_limit(dialect, api):
    api.enqueue(*[Scripted(stall=True)] * 2)
    config = dialect.settings(api, max_retries=1)
    with dialect.provider(ROLE, config) as provider, pytest.raises(ProviderError) as caught:
        provider.complete(request(scene_png()))

    assert len(api.received) == 2
    message = str(caught.value)
    assert "timed out after 0.5 s" in message and "2 time(s)" in message
    assert caught.value.retryable


def test_refused_request_is_not_retried(dialect, api):
    api.enqueue(dialect.error(401, "authentication_error", "invalid x-api-key"))
    with (
        dialect.provider(ROLE, dialect.settings(api)) as provider,
        pytest.raises(ProviderError) as caught,
    ):
        provider.complete(request(scene_png()))

    assert len(api.received) == 1
    assert "HTTP 401" in str(caught.value) and not caught.value.retryable
    assert dialect.key_variable in caught.value.hint


def test_malformed_json_is_reasked_with_the_error(dialect, api):
    api.enqueue(dialect.raw_text('{"subtasks": [{"name": "approach_ball",'))
    api.enqueue(dialect.answer(GOOD, "Decomposition"))
    with dialect.provider(ROLE, dialect.settings(api)) as provider:
        completion = provider.complete(request(scene_png()))

    assert completion.value == Decomposition.model_validate(GOOD)
    assert "malformed JSON" in completion.calls[0].error
    reask = dialect.turns(api.received[1].body)
    assert [m["role"] for m in reask] == ["user", "assistant", "user"]
    assert any('"approach_ball",' in text for text in dialect.texts(reask[1]))
    assert any("malformed JSON" in text for text in dialect.texts(reask[2]))
    assert [call.reasked is not None for call in completion.calls] == [True, False]
    assert completion.calls[0].reasked in dialect.texts(reask[2])  # the text it was sent


def test_schema_violation_is_reasked_with_the_validation_error(dialect, api):
    api.enqueue(dialect.answer({"subtasks": [{"name": "Approach Ball!"}]}, "Decomposition"))
    api.enqueue(dialect.answer(GOOD, "Decomposition"))
    with dialect.provider(ROLE, dialect.settings(api)) as provider:
        completion = provider.complete(request(scene_png()))

    assert completion.value == Decomposition.model_validate(GOOD)
    assert completion.calls[0].output is None
    correction = " ".join(dialect.texts(dialect.turns(api.received[1].body)[-1]))
    assert "subtasks.0.description: Field required" in correction
    assert "snake_case" in correction
    if dialect.name == "anthropic":  # a failed tool call is answered with an error tool_result
        (block,) = dialect.turns(api.received[1].body)[-1]["content"]
        assert block["type"] == "tool_result" and block["is_error"] is True
        assert block["tool_use_id"] == "toolu_fake1"


@pytest.mark.parametrize("kind", ["schema", "json"])
def test_reask_limit_reached_is_reported_naming_the_problem(dialect, api, kind):
    if kind == "schema":
        bad, problem = (
            dialect.answer({"subtasks": []}, "Decomposition"),
            ("subtasks: List should have at least 1 item"),
        )
    else:
        bad, problem = dialect.raw_text("subtasks: reach, grasp"), "malformed JSON: Expecting"
    api.enqueue(*[bad] * 3)
    config = dialect.settings(api, max_reasks=2)
    with dialect.provider(ROLE, config) as provider, pytest.raises(ProviderError) as caught:
        provider.complete(request(scene_png()))

    assert len(api.received) == 3
    message = str(caught.value)
    assert "no valid Decomposition in 3 answers" in message
    assert problem in message
    assert not caught.value.retryable
    assert [c.attempt for c in caught.value.calls] == [1, 2, 3]
    assert all(c.error and c.output is None for c in caught.value.calls)
    assert [c.reasked is not None for c in caught.value.calls] == [True, True, False]


def test_missing_api_key_is_a_config_error_naming_the_variable(dialect, api, monkeypatch):
    monkeypatch.delenv(dialect.key_variable)
    with pytest.raises(ConfigError) as caught:
        dialect.provider(ROLE, dialect.settings(api))
    assert dialect.key_variable in str(caught.value)

    monkeypatch.setenv("GTA2_TEST_OTHER_KEY", "sk-other")
    config = dialect.settings(api, api_key_env="GTA2_TEST_OTHER_KEY")
    api.enqueue(dialect.answer(GOOD, "Decomposition"))
    with dialect.provider(ROLE, config) as provider:
        provider.complete(request(scene_png()))
    assert dialect.sent_key(api.received[0]) == "sk-other"


def test_missing_model_is_a_config_error_naming_the_variable(dialect, api):
    with pytest.raises(ConfigError) as caught:
        dialect.provider(ROLE, dialect.settings(api, model=""))
    assert "GTA2_AGENTS__TASK_DECOMPOSER__MODEL" in str(caught.value)


def test_request_from_another_role_is_refused(dialect, api):
    with (
        dialect.provider("skill_generator", dialect.settings(api)) as provider,
        pytest.raises(
            ProviderError, match="role 'skill_generator' got a request from role 'task_decomposer'"
        ),
    ):
        provider.complete(request(scene_png()))
    assert api.received == []


class Pixel(BaseModel):
    """A point the model names in the image (pixels, origin top-left)."""

    label: str
    u: float = Field(ge=0)
    v: float = Field(ge=0)


class PointingAnswer(BaseModel):
    """The Vision Module's kind of question: where in the image is each keypoint?"""

    points: list[Pixel]


def test_any_pydantic_schema_works_not_only_stage_contents(dialect, api):
    png = scene_png()
    ask = CompletionRequest(
        role="pointing",
        system="Point at keypoints.",
        messages=(Message("user", (Text("Where is ball_body_center?"), ImagePart(png))),),
        schema=PointingAnswer,
    )
    api.enqueue(
        dialect.answer({"points": [{"label": "ball_body_center", "u": -3, "v": 4}]}, "x"),
        dialect.answer({"points": [{"label": "ball_body_center", "u": 12.5, "v": 4}]}, "x"),
    )
    with dialect.provider("pointing", dialect.settings(api)) as provider:
        completion = provider.complete(ask)

    assert completion.value == PointingAnswer(points=[Pixel(label="ball_body_center", u=12.5, v=4)])
    assert dialect.schema(api.received[0].body) == PointingAnswer.model_json_schema()
    assert "points.0.u: Input should be greater than or equal to 0" in completion.calls[0].error


def test_the_token_limit_is_raised_to_what_the_request_needs(dialect, api):
    big = CompletionRequest(
        role=ROLE,
        system=SYSTEM,
        messages=request(scene_png()).messages,
        schema=Decomposition,
        output_tokens=9000,
    )
    api.enqueue(dialect.answer(GOOD, "Decomposition"), dialect.answer(GOOD, "Decomposition"))
    with dialect.provider(ROLE, dialect.settings(api, max_tokens=4096)) as provider:
        provider.complete(request(scene_png()))
        provider.complete(big)
    assert [dialect.sent_max_tokens(r.body) for r in api.received] == [4096, 9000]
