"""Backoff timing, JSON parsing of answers and validation-error text."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from common.contracts.skill import Decomposition, LiftedSkill
from common.lib.providers.answers import (
    describe_validation_error,
    parse_json_text,
    validate_candidate,
)
from common.lib.providers.retry import RefusedError, RetryPolicy, TransientError, http_failure
from common.runtime.settings import RoleSettings


def test_backoff_doubles_with_jitter_and_is_capped():
    policy = RetryPolicy(backoff_s=0.5, backoff_max_s=3.0)
    for retry, ceiling in enumerate([0.5, 1.0, 2.0, 3.0, 3.0]):
        delays = [policy.delay_s(retry) for _ in range(50)]
        assert all(ceiling / 2 <= d <= ceiling for d in delays)
        assert max(delays) - min(delays) > 0  # jittered


def test_retry_after_is_honoured_up_to_the_cap():
    policy = RetryPolicy(backoff_s=0.5, backoff_max_s=3.0)
    assert policy.delay_s(0, retry_after_s=2.5) == 2.5
    assert policy.delay_s(0, retry_after_s=60.0) == 3.0


def test_policy_comes_from_role_settings():
    config = RoleSettings(max_retries=7, max_reasks=1, backoff_s=0.2, backoff_max_s=4.0)
    policy = RetryPolicy.from_settings(config)
    assert (policy.max_retries, policy.max_reasks, policy.backoff_s, policy.backoff_max_s) == (
        7,
        1,
        0.2,
        4.0,
    )


@pytest.mark.parametrize("status", [408, 409, 429, 500, 502, 503, 504, 529])
def test_transient_statuses(status):
    failure = http_failure(status, {"error": {"type": "x", "message": "m"}}, "1.5", auth_hint="")
    assert isinstance(failure, TransientError)
    assert failure.retry_after_s == 1.5 and f"HTTP {status} x: m" == failure.message


@pytest.mark.parametrize("status", [400, 401, 403, 404, 413, 422])
def test_refused_statuses(status):
    failure = http_failure(status, {"error": {"message": "no"}}, None, auth_hint="check KEY")
    assert isinstance(failure, RefusedError) and not failure.retryable
    assert ("KEY" in failure.hint) == (status in (401, 403))


@pytest.mark.parametrize(
    "text",
    [
        '{"a": 1}',
        '  {"a": 1}\n',
        '```json\n{"a": 1}\n```',
        '```\n{"a": 1}\n```',
        'Here is the object:\n{"a": 1}\nDone.',
    ],
)
def test_json_answers_are_parsed_forgivingly(text):
    assert parse_json_text(text) == {"a": 1}


@pytest.mark.parametrize("text", ['{"a": 1', "", "yes", "{'a': 1}"])
def test_malformed_json_names_the_problem(text):
    with pytest.raises(ValueError, match="malformed JSON"):
        parse_json_text(text)


def test_validation_errors_are_listed_with_locations_and_inputs():
    with pytest.raises(ValidationError) as caught:
        Decomposition.model_validate({"subtasks": [{"name": "Bad Name!"}], "colour": "red"})
    text = describe_validation_error(caught.value)
    assert "subtasks.0.description: Field required" in text
    assert "subtasks.0.name: Value error, subtask name 'bad_name!' must be snake_case" in text
    assert "(got 'Bad Name!')" in text
    assert "colour: Extra inputs are not permitted" in text


def test_validate_candidate_reports_nested_controller_problems():
    candidate = {
        "steps": [
            {
                "subtask": "approach",
                "controllers": [{"type": "PosAlign", "control": "eef_tcp", "reference": "x"}],
            }
        ]
    }
    value, problem = validate_candidate(candidate, LiftedSkill)
    assert value is None
    assert problem.startswith("schema violation: steps.0.controllers.0.PosAlign.reference")
