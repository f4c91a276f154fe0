"""Executor service: runs each run's latest program on its robot (DESIGN §3, §5).

For every pending ``execution`` work item it resets the run's robot to the run's scene and
seed (re-execution after feedback starts from the same scene configuration), runs the program
with :class:`~services.executor.runner.ProgramRunner` through the robot interface only,
streams decimated telemetry, commits the ``execution`` artifact (with the whole decimated
trajectory), then asks the robot to evaluate the task, which commits ``evaluation``. Work is
partitioned by robot: one program per robot at a time, robots in parallel.
"""

from __future__ import annotations

import threading
from typing import Any

from common.contracts.artifact import ErrorRecord
from common.contracts.errors import Gta2Error, RemoteError
from common.contracts.messages import CommitReply, RoleInfo, WorkItem
from common.contracts.program import Program
from common.contracts.robot import EvaluateRequest, ResetRequest
from common.runtime.bus import Bus
from common.runtime.output import StageOutput
from common.runtime.robot_client import RemoteRobot, StreamingRobot
from common.runtime.service import StageService, run_service
from services.executor.regrounding import BusRegrounder
from services.executor.runner import ProgramRunner
from services.executor.telemetry import TrajectoryRecorder


class ExecutorService(StageService):
    """Runs compiled programs on robots through the robot interface."""

    name = "executor"
    stage = "execution"

    def worker_options(self) -> dict[str, Any]:
        # one thread per robot: one program per robot at a time, robots in parallel; a
        # re-run moves the robot again, so failures are not retried automatically
        return {
            "partition": lambda item: item.request.robot_id,
            "on_committed": self.evaluate,
            "attempts": 1,
        }

    def prepare(self, bus: Bus) -> None:
        self._runners: dict[str, ProgramRunner] = {}
        self._robots: dict[str, RemoteRobot] = {}
        self._lock = threading.Lock()

    def roles(self) -> dict[str, RoleInfo]:
        mode = self.settings.robot.mode
        return {"executor": RoleInfo(provider=f"{mode}@{self.settings.executor.rate_hz:g}Hz")}

    def _robot(self, robot_id: str) -> RemoteRobot:
        """The robot client (lockstep queries, or streams in real-time mode), one per id."""
        assert self.bus is not None
        with self._lock:
            if robot_id not in self._robots:
                kind = StreamingRobot if self.settings.robot.mode == "realtime" else RemoteRobot
                self._robots[robot_id] = kind(
                    self.bus, robot_id, timeout_s=self.settings.executor.robot_timeout_s
                )
            return self._robots[robot_id]

    def _runner(self, robot_id: str) -> ProgramRunner:
        robot = self._robot(robot_id)
        with self._lock:
            if robot_id not in self._runners:
                # a streaming robot paces the loop itself (its states come on the wall clock)
                self._runners[robot_id] = ProgramRunner(robot, self.settings.executor)
            return self._runners[robot_id]

    def process(self, item: WorkItem) -> StageOutput:
        assert self.bus is not None
        program_artifact = self.store.read(item.run_id, "program", item.inputs["program"])
        program = program_artifact.content
        assert isinstance(program, Program)
        request = item.request
        robot = self._robot(request.robot_id)
        reset = robot.reset(
            ResetRequest(
                scene=request.scene,
                seed=request.seed,
                run_id=item.run_id,
                condition=request.condition,
                perturbation=request.perturbation,
            )
        )
        key = self.bus.keys.run_telemetry(item.run_id)
        recorder = TrajectoryRecorder(
            item.run_id,
            [s.name for s in program.steps],
            attempt=item.inputs["program"],
            publish=lambda batch: self.bus.put(key, batch),
        )
        runner = self._runner(request.robot_id)
        runner.telemetry = recorder
        if (request.regrounding or self.settings.executor.regrounding) != "off":
            runner.regrounder = BusRegrounder(
                self.bus,
                self.store,
                robot,
                run_id=item.run_id,
                program=program_artifact.version,
                inputs=program_artifact.inputs,
                producer=self.producer,
                timeout_s=self.settings.executor.reground_timeout_s,
            )
        try:
            execution = runner.run(program, initial_state=reset.robot_state)
        finally:
            runner.telemetry = None
            runner.regrounder = None
        recorder.flush()
        execution = execution.model_copy(update={"trajectory": recorder.trajectory()})
        self.log.info(
            "run %s on %s: %s (%.1f s robot, %.1f s wall) %s",
            item.run_id,
            request.robot_id,
            execution.status,
            execution.sim_time_s,
            execution.wall_time_s,
            execution.reason,
        )
        return StageOutput(content=execution, provider=f"robot/{request.robot_id}")

    def evaluate(self, item: WorkItem, reply: CommitReply) -> None:
        """Ask the robot to measure the task's success before anything else moves it."""
        robot = self._robot(item.request.robot_id)
        try:
            robot.evaluate(
                EvaluateRequest(run_id=item.run_id, execution_version=reply.header.version)
            )
        except RemoteError as exc:
            if exc.code == "unsupported":
                return
            self._evaluation_failed(item, reply, exc)
        except Gta2Error as exc:
            self._evaluation_failed(item, reply, exc)

    def _evaluation_failed(self, item: WorkItem, reply: CommitReply, exc: Gta2Error) -> None:
        self.log.warning("evaluation of %s failed: %s", item.run_id, exc)
        self.store.commit_error(
            ErrorRecord(
                run_id=item.run_id,
                stage="evaluation",
                inputs={"execution": reply.header.version},
                code=exc.code,
                reason=f"the robot could not evaluate the task: {exc.message}",
                retryable=False,
                producer=self.producer,
                hint=f"re-run the execution with 'gta2 retry {item.run_id} --stage execution'",
            )
        )


def main() -> int:
    """``python -m services.executor``."""
    return run_service(ExecutorService)
