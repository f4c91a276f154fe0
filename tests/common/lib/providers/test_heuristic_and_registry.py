"""The heuristic hook, provider selection and the start-up checks of make_provider."""

from __future__ import annotations

import pytest

from common.contracts.artifact import Artifact
from common.contracts.errors import AgentError, ConfigError, ProviderError
from common.contracts.skill import Decomposition
from common.lib.providers.anthropic_provider import AnthropicProvider
from common.lib.providers.base import CompletionRequest, Message, TextPart
from common.lib.providers.config import role_settings, role_table, setting_variable
from common.lib.providers.gemini_provider import GeminiProvider
from common.lib.providers.heuristic import HeuristicProvider
from common.lib.providers.openai_provider import OpenAIProvider
from common.lib.providers.registry import PROVIDERS, make_provider
from common.lib.providers.replay import ArtifactCallSource, ReplayProvider
from common.runtime.settings import RoleSettings, Settings
from tests.support.samples import NOW, observation_sample

ROLE = "task_decomposer"


def ask(**context) -> CompletionRequest[Decomposition]:
    return CompletionRequest(
        role=ROLE,
        system="",
        messages=(Message("user", (TextPart("Put the ball into the basket"),)),),
        schema=Decomposition,
        context=context,
    )


def two_steps(request: CompletionRequest) -> Decomposition:
    words = request.context["instruction"].split()
    return Decomposition.model_validate(
        {"subtasks": [{"name": w.lower(), "description": w} for w in words[:2]]}
    )


def test_heuristic_rules_answer_and_are_recorded():
    provider = make_provider(RoleSettings(), role=ROLE, heuristic=two_steps)
    completion = provider.complete(ask(instruction="Reach Grasp Lift", observation=None))

    assert [s.name for s in completion.value.subtasks] == ["reach", "grasp"]
    (call,) = completion.calls
    assert (call.provider, call.role, call.error) == ("heuristic", ROLE, None)
    assert call.model.endswith("two_steps")
    assert call.output == completion.value.model_dump(mode="json")
    assert call.request == {
        "schema": "Decomposition",
        "context": {"instruction": "str", "observation": "NoneType"},
    }


def test_heuristic_dict_answers_are_validated():
    def rules(request):
        return {"subtasks": [{"name": "reach", "description": "reach it"}]}

    completion = HeuristicProvider(ROLE, rules).complete(ask())
    assert completion.value.subtasks[0].name == "reach"


def test_an_invalid_heuristic_answer_is_reported_as_a_bug():
    provider = HeuristicProvider(ROLE, lambda request: {"subtasks": []})
    with pytest.raises(ProviderError, match="invalid Decomposition: schema violation") as caught:
        provider.complete(ask())
    assert "bug" in caught.value.hint


def test_agent_errors_of_the_rules_pass_through():
    def rules(request):
        raise AgentError("no rule for 'juggle'")

    with pytest.raises(AgentError, match="juggle"):
        HeuristicProvider(ROLE, rules).complete(ask())


def test_heuristic_records_context_types_not_contents():
    provider = HeuristicProvider(ROLE, two_steps)
    completion = provider.complete(ask(instruction="a b", observation=observation_sample()))
    assert completion.calls[0].request["context"]["observation"] == "Observation"


def test_heuristic_runs_replay():
    recorded = HeuristicProvider(ROLE, two_steps).complete(ask(instruction="Reach Grasp"))
    artifact = Artifact(
        run_id="r1",
        stage="decomposition",
        version=1,
        provenance=recorded.provenance("agents"),
        created_at=NOW,
        content=recorded.value,
    )
    replay = ReplayProvider(ROLE, "r1", ArtifactCallSource([artifact]))
    assert replay.complete(ask()).value == recorded.value


def test_make_provider_selects_by_name(monkeypatch):
    monkeypatch.setenv("ANTHROPIC_API_KEY", "a")
    monkeypatch.setenv("OPENAI_API_KEY", "o")
    monkeypatch.setenv("GEMINI_API_KEY", "g")
    built = {
        name: make_provider(
            RoleSettings(provider=name, model="m", replay_run="r1"),
            role=ROLE,
            heuristic=two_steps,
            calls=ArtifactCallSource([]),
        )
        for name in PROVIDERS
    }
    assert isinstance(built["heuristic"], HeuristicProvider)
    assert isinstance(built["anthropic"], AnthropicProvider)
    assert isinstance(built["openai"], OpenAIProvider)
    assert isinstance(built["gemini"], GeminiProvider)
    assert isinstance(built["replay"], ReplayProvider)
    assert {name: p.info().provider for name, p in built.items()} == {n: n for n in built}
    for provider in built.values():
        provider.close()


@pytest.mark.parametrize(
    "config, kwargs, variable",
    [
        (RoleSettings(provider="heuristic"), {}, "GTA2_AGENTS__TASK_DECOMPOSER__PROVIDER"),
        (RoleSettings(provider="replay"), {}, "GTA2_AGENTS__TASK_DECOMPOSER__REPLAY_RUN"),
        (RoleSettings(provider="replay", replay_run="r1"), {}, "calls="),
    ],
)
def test_incomplete_configurations_fail_at_start(config, kwargs, variable):
    with pytest.raises(ConfigError) as caught:
        make_provider(config, role=ROLE, **kwargs)
    assert variable in str(caught.value)


def test_pointing_role_settings_and_variables():
    settings = Settings(grounding={"pointing": {"provider": "openai", "model": "qwen-vl"}})
    assert role_settings(settings, "pointing").model == "qwen-vl"
    assert setting_variable("pointing", "model") == "GTA2_GROUNDING__POINTING__MODEL"
    assert setting_variable("skill_generator", "provider") == (
        "GTA2_AGENTS__SKILL_GENERATOR__PROVIDER"
    )
    with pytest.raises(ConfigError, match=r"unknown role 'planner'.*valid: parameter_setter"):
        role_settings(settings, "planner")


def test_role_table_lists_every_role():
    settings = Settings(
        agents={
            "task_decomposer": {"provider": "anthropic", "model": "claude-x"},
            "skill_generator": {"provider": "replay", "replay_run": "r7"},
        }
    )
    table = role_table(settings)
    assert set(table) == {"task_decomposer", "skill_generator", "parameter_setter", "pointing"}
    assert (table["task_decomposer"].provider, table["task_decomposer"].model) == (
        "anthropic",
        "claude-x",
    )
    assert table["skill_generator"].model == "replay of run r7"
    assert table["pointing"].provider == "heuristic"
