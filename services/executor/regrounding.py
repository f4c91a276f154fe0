"""Re-grounding while a program runs: observe, ground the rest anew, recompile, go on.

At a re-observation point (``executor.regrounding = subtask``: every subtask boundary) the
:class:`BusRegrounder` takes a new observation from the robot and commits it, asks the Vision
Module (``svc/grounding/reground``) to ground the features of the remaining steps in it —
those of held objects keep their values, they move with the gripper — and the compiler
(``svc/compiler/compile``) to compile the result. Each artifact carries a
:class:`~common.contracts.artifact.RegroundMark`: lineage to the new observation, but never a
stage's latest version, so nothing upstream recomputes and feedback still starts from the
run's chain as it was.

The Vision Module also says which of the remaining subtasks' goals the new view shows
already hold (``goals_met`` of the point's record): the runner skips those subtasks.

Failures: a feature the Vision Module cannot find is asked for once more from a fresh
observation, then ends the run (an object that vanished or left the camera's view); a
program the compiler rejects (a target that left the workspace) ends it too; a peer that
does not answer leaves the program as it was, and the point's record says so.
"""

from __future__ import annotations

import logging
import time
import uuid

from common.contracts.artifact import ArtifactCommit, Provenance, RegroundMark
from common.contracts.errors import GroundingError, PeerUnavailableError, RemoteError
from common.contracts.grounding import Grounding
from common.contracts.messages import ArtifactReply, CompileRequest, RegroundRequest
from common.contracts.outcome import Regrounding
from common.contracts.program import Program
from common.contracts.robot import RobotState
from common.runtime.bus import Bus
from common.runtime.robot_interface import Robot
from common.runtime.store_client import StoreClient

logger = logging.getLogger(__name__)

GROUNDING_ATTEMPTS = 2
"""Observations tried at one point before a feature counts as lost."""


class BusRegrounder:
    """The re-observation points of one execution of one run's program (see the module)."""

    def __init__(
        self,
        bus: Bus,
        store: StoreClient,
        robot: Robot,
        *,
        run_id: str,
        program: int,
        inputs: dict[str, int],
        producer: str,
        timeout_s: float,
    ) -> None:
        self.bus, self.store, self.robot = bus, store, robot
        self.run_id = run_id
        self.program_version = program
        self.lifted_skill = inputs["lifted_skill"]
        self.parameters = inputs["parameters"]
        self.grounding = inputs["grounding"]
        """The grounding the running program was compiled from (updated at each point)."""
        self.producer = producer
        self.timeout_s = timeout_s
        self.execution_id = uuid.uuid4().hex[:12]
        self._points = 0

    def _mark(self, step: int) -> RegroundMark:
        self._points += 1
        return RegroundMark(
            execution=self.execution_id, program=self.program_version, point=self._points, step=step
        )

    def reground(
        self, step: int, state: RobotState, program: Program, held: tuple[str, ...]
    ) -> tuple[Program | None, Regrounding]:
        """See :class:`services.executor.runner.Regrounder`."""
        started = time.perf_counter()
        self._split: dict[str, float] = {}
        features = sorted(
            {str(f) for s in program.steps[step:] for c in s.controllers for f in c.features()}
        )
        for attempt in range(1, GROUNDING_ATTEMPTS + 1):
            mark = self._mark(step)
            observation = self._observe(mark)
            remaining = list(dict.fromkeys(s.name for s in program.steps[step:]))
            try:
                grounding, met = self._ground(mark, observation, features, held, remaining)
            except PeerUnavailableError as exc:
                return None, self._record(
                    step, state, started, observation=observation, error=exc.message
                )
            except RemoteError as exc:
                if exc.code != GroundingError.code or attempt == GROUNDING_ATTEMPTS:
                    raise
                logger.info("re-grounding of %s: %s; observing again", self.run_id, exc.message)
                continue
            try:
                compiled = self._compile(mark, grounding)
            except PeerUnavailableError as exc:
                return None, self._record(
                    step,
                    state,
                    started,
                    observation=observation,
                    grounding=grounding,
                    error=exc.message,
                )
            self.grounding = grounding
            content = compiled.artifact.content
            assert isinstance(content, Program)
            record = self._record(
                step,
                state,
                started,
                observation=observation,
                grounding=grounding,
                program=compiled.artifact.version,
            )
            return content, record.model_copy(update={"goals_met": met})
        raise AssertionError("unreachable: the last attempt returns or raises")

    def _timed(self, part: str, since: float) -> float:
        now = time.perf_counter()
        self._split[part] = round(self._split.get(part, 0.0) + now - since, 4)
        return now

    def _observe(self, mark: RegroundMark) -> int:
        started = time.perf_counter()
        observation = self.robot.observe()
        started = self._timed("observe", started)
        reply = self.store.commit(
            ArtifactCommit(
                run_id=self.run_id,
                stage="observation",
                inputs={"request": 1},
                reground=mark,
                provenance=Provenance(
                    producer=self.producer, provider=f"robot/{self.robot.robot_id}"
                ),
                content=observation,
            )
        )
        self._timed("commit", started)
        return reply.header.version

    def _ground(
        self,
        mark: RegroundMark,
        observation: int,
        features: list[str],
        held: tuple[str, ...],
        subtasks: list[str],
    ) -> tuple[int, list[str]]:
        """The re-grounding's version and the remaining subtasks whose goal already holds."""
        request = RegroundRequest(
            run_id=self.run_id,
            lifted_skill=self.lifted_skill,
            observation=observation,
            grounding=self.grounding,
            features=features,
            keep_objects=list(held),
            subtasks=subtasks,
            mark=mark,
        )
        artifact = self._ask("ground", "grounding", "reground", request).artifact
        assert isinstance(artifact.content, Grounding)
        return artifact.version, artifact.content.goals_met

    def _compile(self, mark: RegroundMark, grounding: int) -> ArtifactReply:
        request = CompileRequest(
            run_id=self.run_id,
            lifted_skill=self.lifted_skill,
            parameters=self.parameters,
            grounding=grounding,
            mark=mark,
        )
        return self._ask("compile", "compiler", "compile", request)

    def _ask(
        self, part: str, service: str, operation: str, request: RegroundRequest | CompileRequest
    ) -> ArtifactReply:
        """A service's reply to ``request``, its wall time counted as ``part``."""
        key = self.bus.keys.service_call(service, operation)
        started = time.perf_counter()
        try:
            return self.bus.request(key, request, ArtifactReply, timeout_s=self.timeout_s)
        finally:
            self._timed(part, started)

    def _record(
        self,
        step: int,
        state: RobotState,
        started: float,
        *,
        observation: int,
        grounding: int = 0,
        program: int = 0,
        error: str = "",
    ) -> Regrounding:
        return Regrounding(
            step=step,
            time_s=state.time_s,
            observation=observation,
            grounding=grounding,
            program=program,
            latency_s=round(time.perf_counter() - started, 4),
            split_s=dict(self._split),
            error=error,
        )
