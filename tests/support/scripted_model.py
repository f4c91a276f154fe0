"""A language model that answers from a script, behind a real HTTP server speaking one wire API.

The agents service talks to it through the official SDK exactly as to a hosted model: its
``base_url`` points at a :class:`~tests.common.lib.providers.fake_api.FakeApi` whose reply to
each request is chosen by the output schema the request asks for (``Decomposition``,
``LiftedSkill``, ``ParameterAssignment``). Answers are queued per schema; a queued
:class:`~tests.common.lib.providers.fake_api.Scripted` is sent as it is (a fault: malformed
JSON, an error status), anything else as a valid answer carrying that JSON.

The conformance skills (``tests/support/conformance/<scene>.json``) are what a capable model
would write for each task from the prompts alone: decomposition, lifted skill and parameter
values, in the prompts' vocabulary.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import re
import threading
from collections import defaultdict, deque
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from common.contracts.artifact import TaskRequest
from common.contracts.messages import RunDetail
from common.contracts.robot import SensingCondition
from common.runtime.client import Gta2Client
from services.agents.roles import ROLES
from tests.common.lib.providers.dialects import DIALECTS, Dialect
from tests.common.lib.providers.fake_api import FakeApi, Received, Scripted
from tests.support.deployment import Deployment, ServiceProcess, wait_alive

CONFORMANCE_DIR = Path(__file__).with_name("conformance")
SEED = 3
"""The scene seed of every conformance run (the skills are written for what it shows)."""
CONDITION: SensingCondition = "ideal"
RUN_TIMEOUT_S = 600.0
CELL = ("store", "grounding", "compiler", "executor")
"""The services a conformance cell runs besides the router, the robot and the agents."""
SCHEMA_OF_STAGE = {spec.stage: spec.schema.__name__ for spec in ROLES.values()}
"""``decomposition`` → ``Decomposition``, … (the schema each agent stage answers with)."""


def conformance_scenes() -> list[str]:
    """The scenes that have a conformance skill, sorted."""
    return sorted(path.stem for path in CONFORMANCE_DIR.glob("*.json"))


def conformance_skill(scene: str) -> dict[str, Any]:
    """The conformance skill of ``scene``: instruction, and one answer per agent stage."""
    path = CONFORMANCE_DIR / f"{scene}.json"
    if not path.exists():
        raise FileNotFoundError(
            f"no conformance skill for scene {scene!r}; have: {', '.join(conformance_scenes())}"
        )
    return json.loads(path.read_text(encoding="utf-8"))


class ScriptedModel:
    """One wire API's server answering every agent role from per-schema queues."""

    def __init__(self, dialect: Dialect, port: int = 0) -> None:
        self.dialect = dialect
        self.api = FakeApi(dialect.path, responder=self._respond, port=port)
        self.queues: dict[str, deque[Any]] = defaultdict(deque)
        self.standing: dict[str, Any] = {}
        """Per schema, the answer given whenever its queue is empty."""
        self.asked: list[str] = []
        """The schema of every request received, in order."""
        self._lock = threading.Lock()

    def __enter__(self) -> ScriptedModel:
        self.api.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        self.api.close()

    def queue(self, stage: str, *answers: Any) -> None:
        """Queue the answers to the next requests for ``stage``'s schema, in order."""
        with self._lock:
            self.queues[SCHEMA_OF_STAGE[stage]].extend(answers)

    def always(self, stage: str, answer: Any) -> None:
        """Answer every request for ``stage``'s schema with ``answer`` once its queue is empty
        (for a stage asked a number of times that depends on timing)."""
        with self._lock:
            self.standing[SCHEMA_OF_STAGE[stage]] = answer

    def reset(self) -> None:
        """Forget queued and standing answers and what was asked (between runs)."""
        with self._lock:
            self.queues.clear()
            self.standing.clear()
            self.asked.clear()
        self.api.forget()

    def queue_skill(self, skill: dict[str, Any]) -> None:
        """Queue a conformance skill's three answers."""
        for stage in SCHEMA_OF_STAGE:
            self.queue(stage, skill[stage])

    def pending(self) -> dict[str, int]:
        """Answers queued and not yet asked for, per schema (empty ones left out)."""
        with self._lock:
            return {name: len(q) for name, q in self.queues.items() if q}

    def _respond(self, received: Received) -> Scripted:
        schema = self.dialect.schema(received.body).get("title", "")
        turns = self.dialect.turns(received.body)
        text = "\n".join(self.dialect.texts(turns[0])) if turns else ""
        with self._lock:
            self.asked.append(schema)
        answer = self.pick(schema, text)
        if answer is None:
            message = f"no scripted answer for {schema!r}"
            return self.dialect.error(400, "invalid_request_error", message)
        if isinstance(answer, Scripted):
            return answer
        asked = _ONE_STEP.search(text)
        if asked is not None and schema == "LiftedSkill":
            answer = one_step(answer, asked.group(1))
        return self.dialect.answer(answer, schema)

    def pick(self, schema: str, text: str) -> Any:
        """The answer to a request for ``schema`` whose user text is ``text``: the next
        queued one, else the standing one (None: nothing scripted)."""
        del text
        with self._lock:
            queue = self.queues.get(schema)
            return queue.popleft() if queue else self.standing.get(schema)

    def environment(self, *, timeout_s: float = 30.0) -> dict[str, str]:
        """The variables that point every agent role of a service at this server."""
        env = {self.dialect.key_variable: "sk-conformance"}
        settings = self.dialect.settings(self.api, timeout_s=timeout_s, max_retries=1)
        for role in ROLES:
            prefix = f"GTA2_AGENTS__{role.upper()}__"
            for field in ("provider", "model", "base_url", "timeout_s", "max_retries"):
                env[prefix + field.upper()] = str(getattr(settings, field))
        return env


class Cell:
    """Every service of a deployment but the agents, which start per dialect."""

    def __init__(self, deployment: Deployment) -> None:
        self.deployment = deployment
        self.agents: ServiceProcess | None = None
        self.model: ScriptedModel | None = None
        self.extra: dict[str, str] = {}

    def serve(self, dialect: Dialect, **extra: str) -> ScriptedModel:
        """The scripted model for ``dialect``, with an agents service using it for every role
        (and the settings variables ``extra``)."""
        if self.model is not None and self.model.dialect == dialect and self.extra == extra:
            self.model.reset()
            return self.model
        self.close_agents()
        self.model = ScriptedModel(dialect).__enter__()
        self.extra = extra
        env = self.model.environment() | extra
        self.agents = self.deployment.start("agents", env=env)
        with self.deployment.bus() as bus:
            wait_alive(bus, "agents", timeout_s=60)
        return self.model

    def close_agents(self) -> None:
        if self.agents is not None:
            self.agents.stop()
            self.agents = None
        if self.model is not None:
            self.model.__exit__()
            self.model = None


@contextmanager
def started_cell(data_dir: Path) -> Iterator[Cell]:
    """Router, store, robot ``sim0``, grounding, compiler and executor processes on a private
    deployment; the agents start per dialect (:meth:`Cell.serve`)."""
    deployment = Deployment(data_dir=data_dir)
    cell = Cell(deployment)
    try:
        deployment.start_alive("router")
        deployment.start("sim_robot", "--robot-id", "sim0")
        for service in CELL:
            deployment.start(service)
        with deployment.bus() as bus:
            for service in ("sim_robot", *CELL):
                wait_alive(bus, service, timeout_s=120)
        yield cell
    finally:
        cell.close_agents()
        deployment.stop_all()


@contextmanager
def finished_run(
    cell: Cell, scene: str, *, seed: int = SEED, condition: SensingCondition = CONDITION
) -> Iterator[tuple[Gta2Client, str, RunDetail]]:
    """Submit ``scene``'s conformance instruction and wait until the run ends."""
    instruction = conformance_skill(scene)["instruction"]
    with cell.deployment.bus() as bus:
        client = Gta2Client(bus)
        request = TaskRequest(instruction=instruction, scene=scene, seed=seed, condition=condition)
        run_id = client.submit(request)
        yield client, run_id, client.wait(run_id, timeout_s=RUN_TIMEOUT_S)


_INSTRUCTION = re.compile(r'Instruction: "(.*?)"')
_ONE_STEP = re.compile(r"Write only the step of subtask \d+, ([a-z0-9_]+):")


def one_step(lifted: dict[str, Any], subtask: str) -> dict[str, Any]:
    """The part of a whole lifted skill (JSON) a per-subtask request asks for: that step and
    the placeholders it uses."""
    (step,) = [s for s in lifted["steps"] if s["subtask"] == subtask]
    used = set(re.findall(r'"\$([a-z0-9_]+)"', json.dumps(step)))
    return {
        "steps": [step],
        "parameters": [p for p in lifted["parameters"] if p["name"] in used],
    }


_LABELS = re.compile(r"Objects the camera's segmentation reports: (.*?)\.\n")


def skill_for(text: str) -> dict[str, Any] | None:
    """The conformance skill a request's user text asks for: the instruction's, and of two
    with the same instruction the one using more of the objects the camera reports."""
    instruction = _INSTRUCTION.search(text)
    labels = _LABELS.search(text)
    if instruction is None:
        return None
    seen = {label.replace(" ", "_") for label in (labels.group(1) if labels else "").split(", ")}
    best, best_used = None, -1
    for scene in conformance_scenes():
        skill = conformance_skill(scene)
        if skill["instruction"] != instruction.group(1):
            continue
        named = json.dumps(skill["lifted_skill"])
        used = {label for label in seen if f'"{label}_' in named or f"({label}_" in named}
        if all(f"{label}_" not in named for label in seen - used) and len(used) > best_used:
            best, best_used = skill, len(used)
    return best


class ConformanceServer(ScriptedModel):
    """A scripted model that answers any run of a conformance scene: each request gets the
    part of the scene's skill its schema asks for, the scene told by the request's text."""

    def pick(self, schema: str, text: str) -> Any:
        stage = next((s for s, name in SCHEMA_OF_STAGE.items() if name == schema), None)
        skill = skill_for(text)
        return skill[stage] if stage is not None and skill is not None else None


def main() -> int:
    """Serve the conformance skills over one wire API until interrupted, for ``gta2 bench``
    through the LLM path: ``python -m tests.support.scripted_model anthropic --port 8123``."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("dialect", choices=[d.name for d in DIALECTS])
    parser.add_argument("--port", type=int, default=0, help="loopback port (default: any)")
    args = parser.parse_args()
    dialect = next(d for d in DIALECTS if d.name == args.dialect)
    with ConformanceServer(dialect, port=args.port) as server:
        print(
            f"serving {dialect.name} at {server.api.base_url}{dialect.base_path} "
            f"(model {dialect.model}; scenes {', '.join(conformance_scenes())})",
            flush=True,
        )
        with contextlib.suppress(KeyboardInterrupt):
            threading.Event().wait()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
