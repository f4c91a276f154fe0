"""Build a role's provider from its settings.

``make_provider(config, role=…)`` picks the implementation named by ``config.provider``. All
start-up checks happen here, at construction, so a misconfigured service fails at start with
a ConfigError naming the variable to set: a missing model, a missing API key, a replay with
no run, a heuristic role with no rules.

The heuristic provider's rules belong to the role: the agents service (and the Vision Module)
pass them as ``heuristic=``; the replay provider's recorded calls come from ``calls=`` (the
store client).
"""

from __future__ import annotations

from common.contracts.errors import ConfigError, did_you_mean
from common.lib.providers.anthropic_provider import AnthropicProvider
from common.lib.providers.base import Provider
from common.lib.providers.config import setting_variable
from common.lib.providers.gemini_provider import GeminiProvider
from common.lib.providers.heuristic import HeuristicFn, HeuristicProvider
from common.lib.providers.openai_provider import OpenAIProvider
from common.lib.providers.replay import CallSource, ReplayProvider
from common.lib.providers.retry import RetryPolicy
from common.runtime.settings import ProviderName, RoleSettings

PROVIDERS: tuple[ProviderName, ...] = ("heuristic", "anthropic", "openai", "gemini", "replay")


def make_provider(
    config: RoleSettings,
    *,
    role: str,
    heuristic: HeuristicFn | None = None,
    calls: CallSource | None = None,
    policy: RetryPolicy | None = None,
) -> Provider:
    """The provider ``config`` selects for ``role``.

    ``heuristic`` is the role's rule-based answer (required when the provider is
    ``heuristic``); ``calls`` is where replay reads recorded runs (required for ``replay``);
    ``policy`` overrides the retry policy derived from ``config``.
    """
    if config.provider == "anthropic":
        return AnthropicProvider(role, config, policy=policy)
    if config.provider == "openai":
        return OpenAIProvider(role, config, policy=policy)
    if config.provider == "gemini":
        return GeminiProvider(role, config, policy=policy)
    if config.provider == "heuristic":
        if heuristic is None:
            raise ConfigError(
                f"role {role!r} is set to the heuristic provider, but it has no rules",
                hint=f"set {setting_variable(role, 'provider')} to anthropic, openai or gemini, or "
                "register the role's heuristic when building its provider",
            )
        return HeuristicProvider(role, heuristic, model=config.model)
    if config.provider == "replay":
        if not config.replay_run:
            raise ConfigError(
                f"role {role!r} is set to replay, but no run to replay is named",
                hint=f"set {setting_variable(role, 'replay_run')}=<run id>",
            )
        if calls is None:
            raise ConfigError(
                f"role {role!r} is set to replay run {config.replay_run!r}, but has no call "
                "source to read recorded runs from",
                hint="pass the store client as calls= when building the provider",
            )
        return ReplayProvider(role, config.replay_run, calls)
    raise ConfigError(  # pragma: no cover - RoleSettings.provider is a Literal
        f"unknown provider {config.provider!r} for role {role!r}"
        + did_you_mean(config.provider, PROVIDERS)
    )
