"""Per-role provider selection from the settings file and the environment."""

from __future__ import annotations

import json
import os

import pytest

from common.contracts.errors import ConfigError
from common.contracts.skill import LiftedSkill
from common.lib.providers.anthropic_provider import AnthropicProvider
from common.lib.providers.config import role_table
from common.lib.providers.heuristic import HeuristicProvider
from common.lib.providers.openai_provider import OpenAIProvider
from common.runtime.settings import load_settings
from services.agents.prompting import AgentInputs, build_request
from services.agents.roles import ROLES, role_for_stage, role_provider, role_spec
from tests.common.lib.providers.dialects import OPENAI
from tests.common.lib.providers.fake_api import FakeApi
from tests.support.samples import decomposition, lifted_skill_of, observation_sample

SETTINGS_FILE = """
[agents.task_decomposer]
provider = "anthropic"
model = "claude-file-model"

[agents.skill_generator]
provider = "heuristic"

[agents.parameter_setter]
provider = "heuristic"
model = "rules-v1"
"""


def rules(request):
    raise AssertionError("not called in these tests")


@pytest.fixture
def settings_file(tmp_path, monkeypatch):
    """A private settings file and an environment free of other GTA2_* overrides."""
    for name in list(os.environ):
        if name.startswith("GTA2_"):
            monkeypatch.delenv(name)
    path = tmp_path / "settings.toml"
    path.write_text(SETTINGS_FILE)
    monkeypatch.setenv("GTA2_SETTINGS", str(path))
    monkeypatch.setenv("ANTHROPIC_API_KEY", "sk-ant-test")
    return path


def providers(settings):
    return {role: role_provider(role, settings, heuristic=rules) for role in ROLES}


def test_roles_take_their_providers_from_the_settings_file(settings_file):
    built = providers(load_settings())
    assert isinstance(built["task_decomposer"], AnthropicProvider)
    assert built["task_decomposer"].model == "claude-file-model"
    assert isinstance(built["skill_generator"], HeuristicProvider)
    assert built["parameter_setter"].info().model == "rules-v1"


def test_an_environment_variable_switches_one_role_only(settings_file, monkeypatch):
    before = role_table(load_settings())
    monkeypatch.setenv("GTA2_AGENTS__SKILL_GENERATOR__PROVIDER", "openai")
    monkeypatch.setenv("GTA2_AGENTS__SKILL_GENERATOR__MODEL", "qwen2.5-vl")
    monkeypatch.setenv("GTA2_AGENTS__SKILL_GENERATOR__BASE_URL", "http://127.0.0.1:9/v1")
    monkeypatch.setenv("OPENAI_API_KEY", "none")

    settings = load_settings()
    built = providers(settings)
    after = role_table(settings)

    assert isinstance(built["skill_generator"], OpenAIProvider)
    assert (after["skill_generator"].provider, after["skill_generator"].model) == (
        "openai",
        "qwen2.5-vl",
    )
    assert before["skill_generator"].provider == "heuristic"
    for role in ("task_decomposer", "parameter_setter", "pointing"):
        assert after[role] == before[role], role
    assert isinstance(built["task_decomposer"], AnthropicProvider)
    assert isinstance(built["parameter_setter"], HeuristicProvider)


def test_a_missing_key_fails_at_start_naming_the_variable(settings_file, monkeypatch):
    monkeypatch.setenv("GTA2_AGENTS__PARAMETER_SETTER__PROVIDER", "openai")
    monkeypatch.setenv("GTA2_AGENTS__PARAMETER_SETTER__MODEL", "gpt-test")
    monkeypatch.setenv("GTA2_AGENTS__PARAMETER_SETTER__API_KEY_ENV", "GTA2_TEST_MISSING_KEY")
    with pytest.raises(ConfigError, match="GTA2_TEST_MISSING_KEY"):
        role_provider("parameter_setter", load_settings())


def test_role_lookup_errors_list_the_roles():
    with pytest.raises(ConfigError, match="valid: parameter_setter, skill_generator"):
        role_spec("planner")
    with pytest.raises(ConfigError, match="no agent role produces stage 'grounding'"):
        role_for_stage("grounding")
    assert role_for_stage("lifted_skill").name == "skill_generator"


def test_skill_generator_request_through_the_openai_sdk(monkeypatch):
    """A role's real request, sent by the real SDK: prompt, image and schema arrive."""
    monkeypatch.setenv("OPENAI_API_KEY", "none")
    request = build_request(
        "skill_generator",
        AgentInputs("Put the ball into the basket", observation_sample(), decomposition()),
    )
    with FakeApi(OPENAI.path) as api:
        answer = lifted_skill_of(decomposition()).model_dump(mode="json")
        api.enqueue(OPENAI.answer(answer, "LiftedSkill"))
        with OPENAI.provider("skill_generator", OPENAI.settings(api)) as provider:
            completion = provider.complete(request)

    assert completion.value == lifted_skill_of(decomposition())
    body = api.received[0].body
    assert OPENAI.schema(body) == LiftedSkill.model_json_schema()
    assert "You are the Skill Generator" in OPENAI.system_text(body)
    (user,) = OPENAI.turns(body)
    assert len(OPENAI.images(user)) == 1
    text = "\n".join(OPENAI.texts(user))
    assert "Put the ball into the basket" in text and "1. approach" in text
    recorded = json.dumps(completion.calls[0].request)
    assert "base64" not in recorded and request.images()[0].sha256 in recorded
