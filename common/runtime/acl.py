"""Access control of a secured bus, generated from the manifests (``bus.security.mode =
"tls+acl"``).

Each certificate's common name is a subject: a service (``services/<name>/manifest.toml``)
or a client role (``clients/roles/<role>.toml``: ``operator``, ``viewer``). A subject may do
on the bus exactly what its manifest declares, and the routers deny everything else:

=============  ==========================================  ==========================
manifest use   the subject sends (ingress at its router)   it receives (egress)
=============  ==========================================  ==========================
serves K       declare_queryable K, reply K                query K
queries K      query K                                     reply K
publishes K    put K, delete K                             —
subscribes K   declare_subscriber K                        put K, delete K
=============  ==========================================  ==========================

Every subject may watch liveliness (``alive/**``); a service declares only its own token
(``alive/<service>/*``). A router's certificate (``router``) may do everything: routers of
several hosts link to each other and carry every subject's traffic. The router logs what it
denies (zenoh's access-control trace in the router's log).
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from common.contracts.errors import ConfigError
from common.contracts.keys import Keys
from common.contracts.manifest import KEY_USES, KeyUse, ServiceManifest, with_common_keys
from common.runtime.settings import REPO_ROOT

ROUTER_SUBJECT = "router"
"""The common name of routers' certificates."""

ROLES_DIR = REPO_ROOT / "clients" / "roles"
SERVICES_DIR = REPO_ROOT / "services"

_FLOWS: dict[KeyUse, tuple[tuple[str, tuple[str, ...]], ...]] = {
    "serves": (("ingress", ("declare_queryable", "reply")), ("egress", ("query",))),
    "queries": (("ingress", ("query",)), ("egress", ("reply",))),
    "publishes": (("ingress", ("put", "delete")),),
    "subscribes": (("ingress", ("declare_subscriber",)), ("egress", ("put", "delete"))),
}
"""Per manifest use: (flow, the messages of that flow the subject may exchange)."""

_LIVELINESS_WATCH = (
    ("ingress", ("declare_liveliness_subscriber", "liveliness_query")),
    ("egress", ("liveliness_token",)),
)

_EVERY_MESSAGE = (
    "put",
    "delete",
    "declare_subscriber",
    "query",
    "reply",
    "declare_queryable",
    "liveliness_token",
    "declare_liveliness_subscriber",
    "liveliness_query",
)


def role_names() -> list[str]:
    """The client roles that have a manifest."""
    return sorted(p.stem for p in ROLES_DIR.glob("*.toml"))


def _read(path: Path) -> ServiceManifest:
    try:
        return ServiceManifest.model_validate(tomllib.loads(path.read_text(encoding="utf-8")))
    except (OSError, tomllib.TOMLDecodeError, ValueError) as exc:
        raise ConfigError(f"cannot read the manifest {path}: {exc}") from exc


def role_manifest(identity: str) -> ServiceManifest:
    """What a certificate's holder may do: a client role's manifest, or a service's (a tool
    that presents a service's certificate may do what that service may); an unknown name
    lists the known ones."""
    path = ROLES_DIR / f"{identity}.toml"
    if path.is_file():
        return _read(path)
    services = {m.service: m for m in service_manifests()}
    if identity in services:
        return services[identity]
    raise ConfigError(
        f"unknown identity {identity!r}; roles: {', '.join(role_names())}; services: "
        + ", ".join(sorted(services)),
        hint="set bus.security.identity to a role or a service name",
    )


def service_manifests() -> list[ServiceManifest]:
    """Every service's manifest, with the keys every service has (health)."""
    return [with_common_keys(_read(path)) for path in sorted(SERVICES_DIR.glob("*/manifest.toml"))]


def subject_manifests() -> list[ServiceManifest]:
    """Every subject of the access control: each service (the router among them) and each
    client role; their names are the common names of the deployment's certificates."""
    return [*service_manifests(), *(role_manifest(r) for r in role_names())]


def _rule(rule_id: str, flow: str, messages: tuple[str, ...], keys: list[str]) -> dict[str, Any]:
    return {
        "id": rule_id,
        "permission": "allow",
        "flows": [flow],
        "messages": list(messages),
        "key_exprs": sorted(set(keys)),
    }


def access_control(prefix: str, manifests: list[ServiceManifest] | None = None) -> dict[str, Any]:
    """The routers' ``access_control`` configuration for a deployment under ``prefix``.

    ``manifests``: the subjects (default: every service and every client role).
    """
    keys = Keys(prefix)
    subjects = manifests or subject_manifests()
    rules: list[dict[str, Any]] = []
    policies: list[dict[str, Any]] = []
    watch = []
    for flow, messages in _LIVELINESS_WATCH:
        watch.append(_rule(f"liveliness:{flow}", flow, messages, [keys.expand("alive/**")]))
    rules += watch
    for manifest in subjects:
        name = manifest.service
        if name == ROUTER_SUBJECT:
            continue  # routers may do everything (below)
        own: list[str] = [r["id"] for r in watch]
        for use in KEY_USES:
            decls = manifest.uses(use)
            if not decls:
                continue
            for flow, messages in _FLOWS[use]:
                # a query may name many queryables at once (svc/*/health): the queries a
                # queryable receives are matched against its key with placeholders open
                values = {} if (use, flow) == ("serves", "egress") else {"service": name}
                exprs = [keys.expand(d.key, **values) for d in decls]
                rule_id = f"{name}:{use}:{flow}"
                rules.append(_rule(rule_id, flow, messages, exprs))
                own.append(rule_id)
        if manifest.uses("serves"):  # a service: it holds its own liveliness token
            rule_id = f"{name}:alive"
            token = keys.alive_instances(name)
            rules.append(_rule(rule_id, "ingress", ("liveliness_token",), [token]))
            own.append(rule_id)
        policies.append({"id": name, "rules": own, "subjects": [name]})
    for flow in ("ingress", "egress"):
        rules.append(_rule(f"router:{flow}", flow, _EVERY_MESSAGE, [keys.expand("**")]))
    policies.append(
        {"id": ROUTER_SUBJECT, "rules": ["router:ingress", "router:egress"], "subjects": ["router"]}
    )
    names = [p["id"] for p in policies]
    return {
        "enabled": True,
        "default_permission": "deny",
        "rules": rules,
        "subjects": [{"id": n, "cert_common_names": [n]} for n in names],
        "policies": policies,
    }
