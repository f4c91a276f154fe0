"""The walls between the layers, as rules over every import of the tree (STYLE.md).

A rule names which files it covers and which imported modules it forbids there. Violations
name the file, the line and the rule, so a forbidden import is found where it is written.
"""

from __future__ import annotations

import ast
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

SOURCE_ROOTS = ("common", "services", "clients", "deploy")


@dataclass(frozen=True)
class Import:
    """One imported module (absolute, dotted) and where."""

    path: str  # relative to the repository root, with '/'
    line: int
    module: str

    @property
    def package(self) -> str:
        """The importing file's package: ``services/agents/main.py`` → ``services.agents``."""
        return ".".join(Path(self.path).with_suffix("").parts[:-1])


@dataclass(frozen=True)
class Rule:
    """``forbids(import)`` is True where the import breaks the rule."""

    name: str
    covers: Callable[[str], bool]
    forbids: Callable[[Import], bool]


def _under(*prefixes: str) -> Callable[[str], bool]:
    return lambda path: any(path == p or path.startswith(p + "/") for p in prefixes)


def _is(module: str, *names: str) -> bool:
    return any(module == n or module.startswith(n + ".") for n in names)


def _service_of(dotted: str) -> str | None:
    parts = dotted.split(".")
    return parts[1] if len(parts) > 1 and parts[0] == "services" else None


RULES: tuple[Rule, ...] = (
    Rule(
        "common imports no service and no client",
        _under("common"),
        lambda i: _is(i.module, "services", "clients"),
    ),
    Rule(
        "a service imports no other service and no client (they talk over the bus)",
        _under("services"),
        lambda i: (
            _is(i.module, "clients")
            or (_service_of(i.module) not in (None, _service_of(i.package)))
        ),
    ),
    Rule(
        "clients import no service (they talk to a deployment over the bus)",
        _under("clients", "deploy"),
        lambda i: _is(i.module, "services"),
    ),
    Rule(
        "the agents and the Vision Module never import the simulator, MuJoCo or pinocchio",
        _under("services/agents", "services/grounding"),
        lambda i: _is(i.module, "services.sim_robot", "mujoco", "pinocchio"),
    ),
    Rule(
        "the executor knows only the robot interface: no simulator, MuJoCo or pinocchio",
        _under("services/executor"),
        lambda i: _is(i.module, "services.sim_robot", "mujoco", "pinocchio"),
    ),
    Rule(
        "only services/sim_robot touches MuJoCo",
        lambda path: not _under("services/sim_robot")(path),
        lambda i: _is(i.module, "mujoco"),
    ),
    Rule(
        "pinocchio only in services/sim_robot (the controller's model) and services/viz (the "
        "arm drawn from its description file)",
        lambda path: not _under("services/sim_robot", "services/viz")(path),
        lambda i: _is(i.module, "pinocchio"),
    ),
    Rule(
        "the wire contracts import no runtime (a client needs only common.contracts)",
        _under("common/contracts"),
        lambda i: _is(i.module, "common.runtime"),
    ),
)


def _absolute(node: ast.ImportFrom, package: str) -> str:
    if not node.level:
        return node.module or ""
    base = package.split(".")
    base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
    return ".".join([*base, node.module] if node.module else base)


def imports_of(path: Path, root: Path) -> Iterator[Import]:
    """Every import statement of one file (top level and inside functions)."""
    relative = path.relative_to(root).as_posix()
    package = ".".join(Path(relative).with_suffix("").parts[:-1])
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=relative)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield Import(relative, node.lineno, alias.name)
        elif isinstance(node, ast.ImportFrom):
            module = _absolute(node, package)
            yield Import(relative, node.lineno, module)
            if "." not in module:  # "from services import grounding" imports a service
                for alias in node.names:
                    yield Import(relative, node.lineno, f"{module}.{alias.name}")


def violations(root: Path, rules: tuple[Rule, ...] = RULES) -> list[str]:
    """``file:line: imports X — rule`` for every forbidden import under the source roots."""
    found = []
    for top in SOURCE_ROOTS:
        for path in sorted((root / top).rglob("*.py")):
            for imp in imports_of(path, root):
                for rule in rules:
                    if rule.covers(imp.path) and rule.forbids(imp):
                        found.append(f"{imp.path}:{imp.line}: imports {imp.module} — {rule.name}")
    return sorted(set(found))
