"""The robot interface over the bus: :class:`RemoteRobot` implements
:class:`common.robot_interface.Robot` with ``robot/<id>/{reset,observe,step,evaluate}`` queries.

A robot that stops answering raises :class:`~common.errors.PeerUnavailableError` after the
configured timeout; the executor turns that into a safe stop.
"""

from __future__ import annotations

import time

from common.bus import Bus
from common.errors import PeerUnavailableError
from common.schema.messages import Empty
from common.schema.observation import Observation
from common.schema.outcome import Evaluation
from common.schema.robot import EvaluateRequest, ResetReply, ResetRequest, RobotState, StepRequest


class RemoteRobot:
    """A robot served by another process (the simulator or a real arm driver)."""

    def __init__(self, bus: Bus, robot_id: str, *, timeout_s: float = 5.0,
                 reset_timeout_s: float = 60.0) -> None:
        self.bus = bus
        self.robot_id = robot_id
        self.timeout_s = timeout_s
        self.reset_timeout_s = reset_timeout_s

    def _key(self, operation: str) -> str:
        return self.bus.keys.robot(self.robot_id, operation)

    def reset(self, request: ResetRequest) -> ResetReply:
        """Reset the world (slow: the simulator rebuilds and settles the scene)."""
        return self.bus.request(self._key("reset"), request, ResetReply,
                                timeout_s=self.reset_timeout_s)

    def observe(self) -> Observation:
        """Render the camera and report the state."""
        return self.bus.request(self._key("observe"), Empty(), Observation,
                                timeout_s=self.reset_timeout_s)

    def step(self, request: StepRequest) -> RobotState:
        """Lockstep: apply a command for ``duration_s`` of robot time."""
        return self.bus.request(self._key("step"), request, RobotState, timeout_s=self.timeout_s)

    def evaluate(self, request: EvaluateRequest) -> Evaluation:
        """The task's success predicate (simulated robots)."""
        return self.bus.request(self._key("evaluate"), request, Evaluation,
                                timeout_s=self.reset_timeout_s)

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
