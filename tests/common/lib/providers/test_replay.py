"""Replay: record a run against a live (local) server, then rerun it with the server gone."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.artifact import Artifact
from common.contracts.errors import NotFoundError, ProviderError
from common.contracts.grounding import Grounding
from common.contracts.skill import Decomposition, LiftedSkill, ParameterAssignment
from common.lib.providers.anthropic_provider import AnthropicProvider
from common.lib.providers.base import Completion, CompletionRequest, ImagePart, Message, TextPart
from common.lib.providers.images import encode_png
from common.lib.providers.registry import make_provider
from common.lib.providers.replay import ArtifactCallSource, ReplayProvider
from common.runtime.settings import RoleSettings
from tests.common.lib.providers.dialects import ANTHROPIC
from tests.common.lib.providers.fake_api import FakeApi
from tests.support.samples import NOW

RUN = "run-recorded"
DECOMPOSITIONS = [
    {"subtasks": [{"name": "reach", "description": "Move above the ball."}]},
    {
        "subtasks": [
            {"name": "reach", "description": "Move above the ball."},
            {"name": "grasp", "description": "Close on the ball."},
        ]
    },
]
LIFTED = {
    "steps": [
        {
            "subtask": "reach",
            "controllers": [
                {
                    "type": "PosAlign",
                    "control": "eef_tcp",
                    "reference": "ball_body_center",
                    "axis": "world_z",
                    "offset": "$hover_height",
                }
            ],
        }
    ],
    "parameters": [{"name": "hover_height", "quantity": "length"}],
}
PARAMETERS = {"values": {"hover_height": {"value": 10, "unit": "cm"}}}
STAGE_OF = {
    "task_decomposer": "decomposition",
    "skill_generator": "lifted_skill",
    "parameter_setter": "parameters",
}
SCHEMA_OF = {
    "task_decomposer": Decomposition,
    "skill_generator": LiftedSkill,
    "parameter_setter": ParameterAssignment,
}
# The order the run asked in: decomposition, refined decomposition, skill, parameters.
ORDER = ["task_decomposer", "task_decomposer", "skill_generator", "parameter_setter"]


def ask(role: str, index: int) -> CompletionRequest:
    png = encode_png(np.full((8, 8, 3), 40 * index, dtype=np.uint8))
    text = TextPart(f"request {index} of {role}")
    return CompletionRequest(
        role=role,
        system=f"You are the {role}.",
        messages=(Message("user", (text, ImagePart(png))),),
        schema=SCHEMA_OF[role],
    )


def artifact(role: str, version: int, completion: Completion) -> Artifact:
    return Artifact(
        run_id=RUN,
        stage=STAGE_OF[role],
        version=version,
        provenance=completion.provenance("agents/test"),
        created_at=NOW,
        content=completion.value,
    )


def run(providers: dict[str, object]) -> list[Artifact]:
    versions: dict[str, int] = {}
    artifacts = []
    for index, role in enumerate(ORDER):
        completion = providers[role].complete(ask(role, index))
        versions[role] = versions.get(role, 0) + 1
        artifacts.append(artifact(role, versions[role], completion))
    return artifacts


@pytest.fixture
def recorded(monkeypatch) -> tuple[list[Artifact], FakeApi]:
    """A run recorded against the fake Anthropic server, with a 429 and a re-ask in it."""
    monkeypatch.setenv("ANTHROPIC_API_KEY", "sk-test")
    with FakeApi(ANTHROPIC.path) as api:
        api.enqueue(
            ANTHROPIC.answer(DECOMPOSITIONS[0], "Decomposition"),
            ANTHROPIC.error(429, "rate_limit_error", "slow down", retry_after="0"),
            ANTHROPIC.answer(DECOMPOSITIONS[1], "Decomposition"),
            ANTHROPIC.answer({"steps": []}, "LiftedSkill"),  # re-asked
            ANTHROPIC.answer(LIFTED, "LiftedSkill"),
            ANTHROPIC.answer(PARAMETERS, "ParameterAssignment"),
        )
        providers = {role: AnthropicProvider(role, ANTHROPIC.settings(api)) for role in SCHEMA_OF}
        artifacts = run(providers)
        for provider in providers.values():
            provider.close()
        assert len(api.received) == 6
    return artifacts, api


def test_replay_reproduces_the_artifacts_exactly_without_a_server(recorded):
    artifacts, api = recorded
    source = ArtifactCallSource(artifacts)
    replays = {role: ReplayProvider(role, RUN, source) for role in SCHEMA_OF}

    replayed = run(replays)

    assert len(api.received) == 6  # the (closed) server saw nothing more
    assert [a.content for a in replayed] == [a.content for a in artifacts]
    assert [a.content.model_dump_json() for a in replayed] == [
        a.content.model_dump_json() for a in artifacts
    ]
    for original, again in zip(artifacts, replayed, strict=True):
        assert again.provenance.provider == "replay"
        assert again.provenance.model == original.provenance.model
        (call,) = again.provenance.calls
        assert call.output == original.provenance.calls[-1].output
        assert call.response == original.provenance.calls[-1].response
        assert call.tokens_in == 0


def test_a_replayed_run_replays_again(recorded):
    artifacts, _ = recorded
    first = run({r: ReplayProvider(r, RUN, ArtifactCallSource(artifacts)) for r in SCHEMA_OF})
    second = run({r: ReplayProvider(r, RUN, ArtifactCallSource(first)) for r in SCHEMA_OF})
    assert [a.content for a in second] == [a.content for a in artifacts]


def test_replay_is_selected_by_settings(recorded):
    artifacts, _ = recorded
    config = RoleSettings(provider="replay", replay_run=RUN)
    provider = make_provider(config, role="parameter_setter", calls=ArtifactCallSource(artifacts))
    assert provider.info().provider == "replay"
    completion = provider.complete(ask("parameter_setter", 3))
    assert completion.value == ParameterAssignment.model_validate(PARAMETERS)


def test_running_out_of_recorded_answers_is_a_clear_error(recorded):
    artifacts, _ = recorded
    provider = ReplayProvider("skill_generator", RUN, ArtifactCallSource(artifacts))
    provider.complete(ask("skill_generator", 2))
    with pytest.raises(ProviderError, match="all 1 recorded skill_generator answers are served"):
        provider.complete(ask("skill_generator", 2))


def test_a_role_the_run_never_asked_is_a_clear_error(recorded):
    artifacts, _ = recorded
    provider = ReplayProvider("pointing", RUN, ArtifactCallSource(artifacts))
    with pytest.raises(ProviderError) as caught:
        provider.complete(
            CompletionRequest(
                role="pointing",
                system="",
                messages=(Message("user", (TextPart("where?"),)),),
                schema=Grounding,
            )
        )
    message = str(caught.value)
    assert "no answers for role 'pointing'" in message
    assert "parameter_setter, skill_generator, task_decomposer" in message


def test_a_request_from_another_role_is_refused(recorded):
    artifacts, _ = recorded
    provider = ReplayProvider("skill_generator", RUN, ArtifactCallSource(artifacts))
    with pytest.raises(ProviderError, match="got a request from role 'task_decomposer'"):
        provider.complete(ask("task_decomposer", 0))


def test_a_recorded_answer_of_another_schema_is_refused(recorded):
    artifacts, _ = recorded
    provider = ReplayProvider("parameter_setter", RUN, ArtifactCallSource(artifacts))
    wrong = CompletionRequest(
        role="parameter_setter",
        system="",
        messages=(Message("user", (TextPart("x"),)),),
        schema=Decomposition,
    )
    with pytest.raises(ProviderError, match="not a valid Decomposition"):
        provider.complete(wrong)


def test_an_unknown_run_is_not_found(recorded):
    artifacts, _ = recorded
    provider = ReplayProvider("task_decomposer", "run-missing", ArtifactCallSource(artifacts))
    with pytest.raises(NotFoundError, match=r"run-missing.*valid: run-recorded"):
        provider.complete(ask("task_decomposer", 0))
