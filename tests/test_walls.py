"""The layers' walls hold: every import of the tree is read and checked (STYLE.md)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from common.runtime.settings import REPO_ROOT
from tests.support.walls import violations


def test_no_import_crosses_a_wall():
    found = violations(REPO_ROOT)
    assert not found, "forbidden imports:\n" + "\n".join(found)


@pytest.mark.parametrize(
    ("path", "source", "rule"),
    [
        ("common/runtime/x.py", "from services.store.db import StoreDB\n", "common imports no"),
        ("services/compiler/x.py", "import services.executor.runner\n", "no other service"),
        ("services/agents/x.py", "from services import grounding\n", "no other service"),
        ("services/grounding/x.py", "import mujoco\n", "never import the simulator"),
        ("services/compiler/x.py", "import pinocchio\n", "pinocchio only in"),
        ("services/viz/x.py", "import mujoco\n", "only services/sim_robot touches MuJoCo"),
        ("services/executor/x.py", "from services.sim_robot import sim\n", "robot interface"),
        ("clients/cli/x.py", "from services.viz.recording import Recorder\n", "import no service"),
        ("common/contracts/x.py", "from ..runtime import bus\n", "import no runtime"),
    ],
)
def test_a_forbidden_import_is_named_with_its_file_line_and_rule(tmp_path, path, source, rule):
    file = tmp_path / path
    file.parent.mkdir(parents=True)
    file.write_text("from __future__ import annotations\n\n" + source)
    found = violations(tmp_path)
    assert found and all(f.startswith(f"{path}:3: imports ") for f in found), found
    assert any(rule in f for f in found), found


def test_only_the_settings_module_reads_the_environment():
    readers = []
    for top in ("common", "services", "clients", "deploy"):
        for path in sorted((REPO_ROOT / top).rglob("*.py")):
            relative = path.relative_to(REPO_ROOT).as_posix()
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.Attribute) and node.attr in ("environ", "getenv"):
                    readers.append(f"{relative}:{node.lineno}")
    allowed = Path("common/runtime/settings.py").as_posix()
    assert all(r.startswith(allowed + ":") for r in readers), readers
