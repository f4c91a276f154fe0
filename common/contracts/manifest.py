"""Service manifests: the keys a service serves, subscribes to, publishes and queries.

Each service declares its manifest as data beside its ``main`` (``services/<name>/
manifest.toml``). The service base declares queryables and subscribers from it, the bus
refuses a key the manifest does not declare, ``gta2 status --keys`` prints it, and access
control can be generated from it. Every service also serves ``svc/{service}/health`` and holds
the liveliness token ``alive/{service}/{instance}``; :func:`with_common_keys` adds both.

Keys are templates relative to the deployment prefix: chunks are literal words, Zenoh
wildcards (``*``, ``**``) or placeholders in braces (``{run_id}``, ``{stage}``,
``{robot_id}``, ``{service}``, ``{instance}``). A placeholder the service knows (its robot id)
is filled in when it declares the key; one it does not (a run id) matches any chunk.
"""

from __future__ import annotations

import re
from typing import Literal

from pydantic import Field, field_validator

from common.contracts.base import Model

KeyUse = Literal["serves", "subscribes", "publishes", "queries"]
KEY_USES: tuple[KeyUse, ...] = ("serves", "subscribes", "publishes", "queries")

PLACEHOLDERS = ("run_id", "stage", "robot_id", "service", "instance")
_CHUNK = re.compile(r"^(\*\*|\*|\{[a-z_]+\}|[A-Za-z0-9][A-Za-z0-9_.\-]*)$")


def check_template(template: str) -> str:
    """Validate a key template (see the module docstring); the error names the bad chunk."""
    for chunk in template.split("/"):
        if not _CHUNK.match(chunk):
            raise ValueError(
                f"key template {template!r}: chunk {chunk!r} is not a word, '*', '**' or a "
                "placeholder"
            )
        if chunk.startswith("{") and chunk[1:-1] not in PLACEHOLDERS:
            raise ValueError(
                f"key template {template!r}: unknown placeholder {chunk}; valid: "
                + ", ".join("{" + p + "}" for p in PLACEHOLDERS)
            )
    return template


class KeyDecl(Model):
    """One key a service uses, with its payload schemas (names in the bus registry).

    ``payload`` is the request schema of a queryable (``serves``/``queries``) or the sample
    schema of a stream (``subscribes``/``publishes``); ``reply`` the reply schema of a
    queryable. ``handler`` names the service method the base binds to a served or subscribed
    key (none: the key is used by a helper the service owns, e.g. its store client).
    ``when`` names a boolean property of the service that must be true for the key to be
    declared (a real-time-only stream).
    """

    key: str
    payload: list[str] = Field(min_length=1)
    reply: list[str] = Field(default_factory=list)
    handler: str | None = None
    when: str | None = None
    description: str = ""

    @field_validator("key")
    @classmethod
    def _template(cls, value: str) -> str:
        return check_template(value)


class ServiceManifest(Model):
    """Every key one service uses, by how it uses it."""

    service: str
    description: str = ""
    serves: list[KeyDecl] = Field(default_factory=list)
    subscribes: list[KeyDecl] = Field(default_factory=list)
    publishes: list[KeyDecl] = Field(default_factory=list)
    queries: list[KeyDecl] = Field(default_factory=list)

    def uses(self, use: KeyUse) -> list[KeyDecl]:
        """The declarations of one use."""
        return list(getattr(self, use))

    def lines(self) -> list[str]:
        """One line per key, for ``gta2 status --keys``."""
        out = []
        for use in KEY_USES:
            for decl in self.uses(use):
                schemas = " | ".join(decl.payload)
                if decl.reply:
                    schemas += " → " + " | ".join(decl.reply)
                when = f" (when {decl.when})" if decl.when else ""
                out.append(f"{use:<10} {decl.key:<32} {schemas}{when}")
        return out


HEALTH_KEY = KeyDecl(
    key="svc/{service}/health",
    payload=["Empty"],
    reply=["Health"],
    handler="answer_health",
    description="this instance's health, version, providers and manifest",
)


def with_common_keys(manifest: ServiceManifest) -> ServiceManifest:
    """The manifest plus the health queryable every service serves."""
    if any(d.key == HEALTH_KEY.key for d in manifest.serves):
        return manifest
    return manifest.model_copy(update={"serves": [HEALTH_KEY, *manifest.serves]})
