"""Simulated-robot service: one MuJoCo world and arm per process, served on the bus.

Queryables ``robot/<id>/{observe, reset, step, evaluate}`` (lockstep: the world advances only on
``step``); in real-time mode (``robot.mode = "realtime"``) the world runs on the wall clock,
takes the latest ``RobotCommand`` from ``robot/<id>/command`` and publishes ``RobotState`` on
``robot/<id>/state``. At the start of every run on this robot it commits the run's
``observation``, rendered in a scratch world reset to the run's scene and seed (the live world
may be busy executing another run); the executor resets the live world to the same scene and
seed before it executes, which reproduces that exact initial state. ``evaluate`` measures the
task's success predicate and commits the ``evaluation`` artifact.
"""

from __future__ import annotations

import argparse
import threading
import time

import numpy as np

from common.contracts.artifact import ArtifactCommit, Feedback, Provenance
from common.contracts.errors import ConflictError, Gta2Error, ValidationFailedError
from common.contracts.grounding import Grounding
from common.contracts.messages import (
    SCENES_DETAIL,
    ArtifactAnnouncement,
    Empty,
    RoleInfo,
    WorkItem,
)
from common.contracts.observation import Observation
from common.contracts.outcome import Evaluation
from common.contracts.robot import (
    EvaluateRequest,
    ResetReply,
    ResetRequest,
    RobotCommand,
    RobotState,
    SensingCondition,
    StepRequest,
)
from common.lib.perception.burst import fuse_burst, take_burst
from common.runtime.bus import Bus
from common.runtime.output import StageOutput
from common.runtime.service import Service, run_service
from common.runtime.settings import Settings
from common.runtime.stage_worker import StageWorker
from common.runtime.store_client import StoreClient
from services.sim_robot.grounding_error import grounding_errors
from services.sim_robot.scenes import SCENES, scene_class
from services.sim_robot.scenes.clutter import distractor_centers
from services.sim_robot.sim import SimRobot, home_command

REALTIME_PERIOD_S = 0.01  # physics advanced and state published every 10 ms of wall time


def camera_view(robot: SimRobot, condition: SensingCondition) -> Observation:
    """What the camera node hands over: the frame (ideal), or a short burst filtered and
    tracked into one view (realistic, :mod:`common.lib.perception.burst`)."""
    if condition == "ideal":
        return robot.observe()
    return fuse_burst(take_burst(robot.observe))


class SimRobotService(Service):
    """A simulated UR5e-class arm with gripper, F/T sensor and RGB-D camera."""

    name = "sim_robot"

    def __init__(
        self, settings: Settings, instance: str | None = None, robot_id: str | None = None
    ) -> None:
        self.robot_id = robot_id or settings.robot.ids[0]
        super().__init__(settings, instance or self.robot_id)
        width, height = settings.robot.render_width, settings.robot.render_height
        self.robot = SimRobot(self.robot_id, width=width, height=height)
        self.scratch = SimRobot(self.robot_id, width=width, height=height)
        self._world = threading.Lock()  # one MuJoCo world, many request threads
        self._command: RobotCommand | None = None
        self._realtime = settings.robot.mode == "realtime"
        self._episode: tuple[str, int, str | None, SensingCondition] | None = None
        self._truth: tuple[dict[str, np.ndarray], dict[str, np.ndarray]] = ({}, {})

    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--robot-id", help="robot id (default: the first of robot.ids)")
        parser.add_argument(
            "--robot-index",
            type=int,
            help="use robot.ids[N] (the supervisor numbers its processes)",
        )

    @classmethod
    def from_arguments(cls, settings: Settings, args: argparse.Namespace) -> SimRobotService:
        robot_id = args.robot_id
        if robot_id is None and args.robot_index is not None:
            ids = settings.robot.ids
            if not 0 <= args.robot_index < len(ids):
                raise ValidationFailedError(
                    f"--robot-index {args.robot_index} is outside robot.ids {ids}"
                )
            robot_id = ids[args.robot_index]
        return cls(settings, instance=args.instance, robot_id=robot_id)

    def roles(self) -> dict[str, RoleInfo]:
        return {
            "robot": RoleInfo(provider=f"mujoco/{self.settings.robot.mode}", model=self.robot_id)
        }

    def health_detail(self) -> dict[str, str]:
        scene = f"{self._episode[0]} seed {self._episode[1]}" if self._episode else "none"
        return {"robot_id": self.robot_id, "scene": scene, SCENES_DETAIL: ",".join(SCENES)}

    # --- wiring -------------------------------------------------------------------------
    def setup(self, bus: Bus) -> None:
        self.store = StoreClient(bus)
        if self.realtime:
            threading.Thread(target=self._realtime_loop, name="realtime", daemon=True).start()
        self.worker = StageWorker(
            stage="observation",
            bus=bus,
            store=self.store,
            process=self.capture,
            robot_id=self.robot_id,
            producer=f"sim_robot/{self.robot_id}",
        )
        self.worker.start()

    def on_announcement(self, announcement: ArtifactAnnouncement, key: str) -> None:
        """Handler of ``run/*/*`` (manifest): a request may need its observation."""
        self.worker.on_announcement(announcement, key)

    def on_feedback(self, feedback: Feedback, key: str) -> None:
        """Handler of ``run/*/feedback/*`` (manifest)."""
        self.worker.on_feedback(feedback, key)

    def key_values(self) -> dict[str, str]:
        return super().key_values() | {"robot_id": self.robot_id}

    @property
    def realtime(self) -> bool:
        """True in real-time mode (the command/state streams are declared)."""
        return self._realtime

    def catch_up(self) -> None:
        self.worker.catch_up()

    def teardown(self) -> None:
        self.worker.stop()
        with self._world:
            self.robot.close()
            self.scratch.close()

    def queue_depth(self) -> int:
        return self.worker.queue_depth()

    # --- observation at run start -------------------------------------------------------
    def capture(self, item: WorkItem) -> StageOutput:
        """Render the run's scene in the scratch world; the live world is left alone."""
        request = item.request
        scene_class(request.scene)  # unknown scene → a clear error before any work
        self.scratch.reset(
            ResetRequest(
                scene=request.scene,
                seed=request.seed,
                run_id=item.run_id,
                condition=request.condition,
            )
        )
        observation = camera_view(self.scratch, request.condition)
        condition = "" if request.condition == "ideal" else f"/{request.condition}"
        return StageOutput(
            content=observation,
            provider=f"mujoco/{self.robot_id}",
            model=f"{request.scene}#{request.seed}{condition}",
        )

    # --- robot interface ----------------------------------------------------------------
    def observe(self, _request: Empty, _key: str) -> Observation:
        with self._world:
            condition = self._episode[3] if self._episode else "ideal"
            return camera_view(self.robot, condition)

    def reset(self, request: ResetRequest, _key: str) -> ResetReply:
        scene_class(request.scene)
        with self._world:
            reply = self.robot.reset(request)
            self._episode = (request.scene, request.seed, request.run_id, request.condition)
            # the run-start truth, for the evaluator's grounding error (never the pipeline's)
            scene = self.robot.scene
            keypoints = {**distractor_centers(scene), **scene.ground_truth_keypoints()}
            self._truth = (keypoints, scene.ground_truth_axes())
            self._command = home_command()
        return reply

    def step(self, request: StepRequest, _key: str) -> RobotState:
        if self._realtime:
            raise ConflictError(
                f"robot {self.robot_id} runs in real time; stream commands on "
                f"{self.bus.keys.robot(self.robot_id, 'command') if self.bus else 'command'}",
                retryable=False,
            )
        with self._world:
            return self.robot.step(request)

    def evaluate(self, request: EvaluateRequest, _key: str) -> Evaluation:
        with self._world:
            if self._episode is None or self._episode[2] not in (None, request.run_id):
                current = self._episode[2] if self._episode else "none"
                raise ConflictError(
                    f"robot {self.robot_id} is on run {current}, not {request.run_id}; the "
                    "scene state of that run is gone",
                    retryable=False,
                )
            evaluation = self.robot.evaluate(request)
            truth = self._truth
        evaluation.metrics.update(self._grounding_errors(request, truth))
        self.store.commit(
            ArtifactCommit(
                run_id=request.run_id,
                stage="evaluation",
                inputs={"execution": request.execution_version},
                provenance=Provenance(
                    producer=f"sim_robot/{self.robot_id}", provider=f"mujoco/{self.robot_id}"
                ),
                content=evaluation,
            )
        )
        self.log.info(
            "run %s evaluated: %s", request.run_id, "success" if evaluation.success else "failure"
        )
        return evaluation

    def _grounding_errors(
        self,
        request: EvaluateRequest,
        truth: tuple[dict[str, np.ndarray], dict[str, np.ndarray]],
    ) -> dict[str, float]:
        """Errors of the grounding the evaluated execution ran on (empty if it is gone)."""
        try:
            execution = self.store.read(request.run_id, "execution", request.execution_version)
            program = self.store.read(request.run_id, "program", execution.inputs["program"])
            grounding = self.store.read(request.run_id, "grounding", program.inputs["grounding"])
        except (Gta2Error, KeyError) as exc:
            self.log.warning("run %s: no grounding to score (%s)", request.run_id, exc)
            return {}
        assert isinstance(grounding.content, Grounding)
        return grounding_errors(grounding.content, *truth)

    # --- real-time mode -----------------------------------------------------------------
    def on_command(self, command: RobotCommand, _key: str) -> None:
        self._command = command

    def _realtime_loop(self) -> None:
        next_tick = time.monotonic()
        while not self.stopping:
            next_tick += REALTIME_PERIOD_S
            command = self._command
            if command is not None and self.bus is not None:
                with self._world:
                    try:
                        state = self.robot.step(
                            StepRequest(command=command, duration_s=REALTIME_PERIOD_S)
                        )
                    except ConflictError:
                        state = None  # no scene loaded yet
                if state is not None:
                    self.bus.put(
                        self.bus.keys.robot(self.robot_id, "state"),
                        state.model_copy(update={"mode": "realtime"}),
                    )
            delay = next_tick - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            else:
                next_tick = time.monotonic()  # fell behind: do not try to catch up


def main() -> int:
    """``python -m services.sim_robot [--robot-id sim0]``."""
    return run_service(SimRobotService)
