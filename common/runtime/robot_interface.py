"""The robot interface the executor programs against (DESIGN §5).

The simulator implements it in process (``services.sim_robot``) and serves it on the bus;
:class:`common.runtime.robot_client.RemoteRobot` is the same interface over Zenoh. A real arm driver
would be a third implementation. Nothing here knows MuJoCo.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from common.contracts.observation import Observation
from common.contracts.outcome import Evaluation
from common.contracts.robot import (
    EvaluateRequest,
    ResetReply,
    ResetRequest,
    RobotState,
    StepRequest,
)


@runtime_checkable
class Robot(Protocol):
    """A robot in lockstep mode: it advances only when stepped."""

    robot_id: str

    def reset(self, request: ResetRequest) -> ResetReply:
        """Rebuild the world for ``request.scene``/``request.seed`` and settle it."""
        ...

    def observe(self) -> Observation:
        """Render the fixed camera and report the robot state, without advancing time."""
        ...

    def step(self, request: StepRequest) -> RobotState:
        """Apply ``request.command`` for ``request.duration_s`` of robot time."""
        ...

    def evaluate(self, request: EvaluateRequest) -> Evaluation:
        """Measure the current scene's success predicate (simulators only)."""
        ...
