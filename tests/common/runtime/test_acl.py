"""The access control generated from the manifests: each subject may do what its manifest
declares and nothing else (the routers enforce it: tests/e2e/test_security.py)."""

from __future__ import annotations

import pytest

from common.contracts.errors import ConfigError
from common.runtime.acl import access_control, role_manifest


def allowed(acl: dict, subject: str, flow: str, message: str) -> set[str]:
    """Key expressions on which ``subject`` may exchange ``message`` in ``flow``."""
    [policy] = [p for p in acl["policies"] if p["id"] == subject]
    rules = {r["id"]: r for r in acl["rules"]}
    return {
        key
        for rule_id in policy["rules"]
        for key in rules[rule_id]["key_exprs"]
        if flow in rules[rule_id]["flows"] and message in rules[rule_id]["messages"]
    }


def test_only_the_executor_may_command_or_step_a_robot():
    acl = access_control("lab")
    assert acl["default_permission"] == "deny"
    for subject in [p["id"] for p in acl["policies"] if p["id"] != "router"]:
        puts = allowed(acl, subject, "ingress", "put")
        queries = allowed(acl, subject, "ingress", "query")
        if subject == "executor":
            assert "lab/robot/*/command" in puts and "lab/robot/*/step" in queries
        else:
            assert not any("/command" in k for k in puts), subject
            assert not any(k.endswith("/step") for k in queries), subject


def test_roles_submit_or_only_read_and_nobody_but_services_writes_the_store():
    acl = access_control("lab")
    assert "lab/task/submit" in allowed(acl, "operator", "ingress", "query")
    assert "lab/task/submit" not in allowed(acl, "viewer", "ingress", "query")
    assert "lab/run/**" in allowed(acl, "viewer", "egress", "put")
    for role in ("operator", "viewer"):
        assert "lab/store/commit" not in allowed(acl, role, "ingress", "query")
    assert "lab/store/commit" in allowed(acl, "agents", "ingress", "query")
    # a service serves its own keys, and holds only its own liveliness token
    assert "lab/task/submit" in allowed(acl, "store", "ingress", "declare_queryable")
    assert allowed(acl, "store", "ingress", "liveliness_token") == {"lab/alive/store/*"}
    # a query that names many queryables reaches each (svc/*/health)
    assert "lab/svc/*/health" in allowed(acl, "store", "egress", "query")


def test_an_unknown_identity_lists_the_roles_and_services():
    with pytest.raises(ConfigError, match="roles: operator, viewer; services: agents"):
        role_manifest("intruder")
