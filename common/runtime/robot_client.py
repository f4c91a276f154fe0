"""The robot interface over the bus: :class:`RemoteRobot` implements
:class:`common.runtime.robot_interface.Robot` with
``robot/<id>/{reset,observe,step,evaluate}`` queries.

A robot that stops answering raises :class:`~common.contracts.errors.PeerUnavailableError` after the
configured timeout; the executor turns that into a safe stop.
"""

from __future__ import annotations

import threading
import time

from common.contracts.errors import PeerUnavailableError
from common.contracts.messages import Empty
from common.contracts.observation import Observation
from common.contracts.outcome import Evaluation
from common.contracts.robot import (
    EvaluateRequest,
    ResetReply,
    ResetRequest,
    RobotState,
    StepRequest,
)
from common.runtime.bus import Bus


class RemoteRobot:
    """A robot served by another process (the simulator or a real arm driver)."""

    def __init__(
        self, bus: Bus, robot_id: str, *, timeout_s: float = 5.0, reset_timeout_s: float = 60.0
    ) -> None:
        self.bus = bus
        self.robot_id = robot_id
        self.timeout_s = timeout_s
        self.reset_timeout_s = reset_timeout_s

    def _key(self, operation: str) -> str:
        return self.bus.keys.robot(self.robot_id, operation)

    def reset(self, request: ResetRequest) -> ResetReply:
        """Reset the world (slow: the simulator rebuilds and settles the scene)."""
        return self.bus.request(
            self._key("reset"), request, ResetReply, timeout_s=self.reset_timeout_s
        )

    def observe(self) -> Observation:
        """Render the camera and report the state."""
        return self.bus.request(
            self._key("observe"), Empty(), Observation, timeout_s=self.reset_timeout_s
        )

    def step(self, request: StepRequest) -> RobotState:
        """Lockstep: apply a command for ``duration_s`` of robot time."""
        return self.bus.request(self._key("step"), request, RobotState, timeout_s=self.timeout_s)

    def evaluate(self, request: EvaluateRequest) -> Evaluation:
        """The task's success predicate (simulated robots)."""
        return self.bus.request(
            self._key("evaluate"), request, Evaluation, timeout_s=self.reset_timeout_s
        )

    def wait_ready(self, timeout_s: float = 60.0) -> None:
        """Block until the robot answers ``observe`` (it may still be starting)."""
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                self.observe()
                return
            except PeerUnavailableError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.1)


class StreamingRobot(RemoteRobot):
    """A robot in real-time mode: commands are streamed, states arrive on their own clock.

    ``step`` publishes the command on ``robot/<id>/command`` and returns the first state
    published at least ``duration_s`` of robot time after the previous one; everything else is
    the same as :class:`RemoteRobot`.
    """

    def __init__(
        self, bus: Bus, robot_id: str, *, timeout_s: float = 5.0, reset_timeout_s: float = 60.0
    ) -> None:
        super().__init__(bus, robot_id, timeout_s=timeout_s, reset_timeout_s=reset_timeout_s)
        self._latest: RobotState | None = None
        self._arrived = threading.Condition()
        bus.subscribe(self._key("state"), self._on_state, RobotState)

    def _on_state(self, state: RobotState, _key: str) -> None:
        with self._arrived:
            self._latest = state
            self._arrived.notify_all()

    def step(self, request: StepRequest) -> RobotState:
        """Stream the command, then wait for the state ``duration_s`` later."""
        with self._arrived:
            start = self._latest.time_s if self._latest is not None else None
        self.bus.put(self._key("command"), request.command)
        deadline = time.monotonic() + self.timeout_s
        with self._arrived:
            while True:
                latest = self._latest
                if latest is not None and (
                    start is None or latest.time_s >= start + request.duration_s - 1e-9
                ):
                    return latest
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise PeerUnavailableError(
                        f"robot {self.robot_id} published no state for {self.timeout_s:.1f} s",
                        hint="is the robot running in real-time mode?",
                    )
                self._arrived.wait(remaining)
