"""Where each role's provider settings live, and the start-up checks on them.

Roles are the provider roles of the stage table (:data:`common.contracts.stages.PROVIDER_ROLES`):
the three language agents under ``settings.agents`` plus ``settings.grounding.pointing`` (the
Vision Module's VLM pointing backend). Each is a
:class:`~common.runtime.settings.RoleSettings`, overridable by ``GTA2_<SECTION>__<ROLE>__<FIELD>``.
"""

from __future__ import annotations

from common.contracts.errors import ConfigError, did_you_mean
from common.contracts.messages import RoleInfo
from common.contracts.stages import PROVIDER_ROLES, ProviderRole
from common.runtime.settings import RoleSettings, Settings, environment_variable

POINTING_ROLE = "pointing"


def role_paths() -> dict[str, tuple[str, str]]:
    """Role name → (settings section, field), e.g. ``pointing → (grounding, pointing)``."""
    return {name: (role.section, role.field) for name, role in PROVIDER_ROLES.items()}


def role_settings(settings: Settings, role: str) -> RoleSettings:
    """The provider settings of ``role``; an unknown role lists the known ones."""
    paths = role_paths()
    if role not in paths:
        raise ConfigError(f"unknown role {role!r}" + did_you_mean(role, paths))
    section, name = paths[role]
    value = getattr(getattr(settings, section), name)
    assert isinstance(value, RoleSettings)
    return value


def setting_variable(role: str, field: str) -> str:
    """The environment variable that overrides ``field`` of ``role``'s settings."""
    provider_role = PROVIDER_ROLES.get(role, ProviderRole(role, "agents", role))
    return f"{provider_role.variable_prefix}__{field}".upper()


def role_table(settings: Settings) -> dict[str, RoleInfo]:
    """Every role's provider and model, for ``gta2 status`` and health replies."""
    table = {}
    for role in role_paths():
        config = role_settings(settings, role)
        model = config.model
        if config.provider == "replay":
            model = f"replay of run {config.replay_run}" if config.replay_run else "replay"
        table[role] = RoleInfo(provider=config.provider, model=model)
    return table


def require_model(role: str, config: RoleSettings) -> str:
    """The configured model name; empty is a ConfigError naming the variable to set."""
    if not config.model.strip():
        raise ConfigError(
            f"role {role!r} uses provider {config.provider!r} but names no model",
            hint=f"set {setting_variable(role, 'model')} or 'model' in the settings file",
        )
    return config.model.strip()


def require_api_key(role: str, config: RoleSettings, default_variable: str) -> str:
    """The API key from the environment (never from a file); missing is a ConfigError.

    The variable is ``config.api_key_env`` if set, else ``default_variable``.
    """
    variable = config.api_key_env or default_variable
    key = environment_variable(variable)
    if not key:
        local = " (local servers accept any value, e.g. 'none')" if config.base_url else ""
        raise ConfigError(
            f"role {role!r} uses provider {config.provider!r} but the environment variable "
            f"{variable} holding its API key is not set",
            hint=f"export {variable}=…{local}, or name another variable with "
            f"{setting_variable(role, 'api_key_env')}",
        )
    return key
