"""The robot interface (DESIGN §5): state, command and the safety envelope.

The executor knows only these models; the simulator is one implementation, a real arm driver
would be another. Everything is in the robot base frame; wrenches are expressed at the TCP.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from common.contracts.base import Model, Pose, Vec3, Version


class SafetyEnvelope(Model):
    """Limits every program and every command must respect.

    ``workspace_min_m``/``workspace_max_m`` bound the TCP position (base frame, m).
    """

    workspace_min_m: Vec3 = (0.15, -0.6, -0.02)
    workspace_max_m: Vec3 = (0.9, 0.6, 0.8)
    max_force_n: float = Field(default=30.0, gt=0)
    max_speed_mps: float = Field(default=0.5, gt=0)
    max_angular_speed_radps: float = Field(default=2.0, gt=0)
    max_grip_force_n: float = Field(default=60.0, gt=0)
    max_step_turn_rad: float = Field(
        default=3.2,
        gt=0,
        description="the most one step may turn the gripper through a waypoint list (rad): "
        "the wrist turns about one turn either way from where a task starts, so a longer turn "
        "is made in strokes, letting go and turning back between them",
    )

    def contains(self, position_m: Vec3, margin_m: float = 0.0) -> bool:
        """True if ``position_m`` is inside the workspace box shrunk by ``margin_m``."""
        return all(
            lo + margin_m <= p <= hi - margin_m
            for p, lo, hi in zip(
                position_m, self.workspace_min_m, self.workspace_max_m, strict=True
            )
        )


class GripperCommand(Model):
    """Open or close the gripper; closing squeezes with at most ``force_n`` newtons; opening
    stops with the fingers ``width_m`` apart (m; None: all the way)."""

    action: Literal["open", "close"] = "open"
    force_n: float = Field(default=20.0, ge=0)
    width_m: float | None = Field(default=None, gt=0)


class RobotCommand(Model):
    """One command to the robot's low-level controller.

    * ``tcp_target``: desired TCP pose (base frame).
    * ``stiffness``: Cartesian stiffness, 3 translational (N/m) then 3 rotational (N·m/rad),
      expressed along the base axes.
    * ``force_directions``: orthonormal unit vectors (base frame, at most 3) spanning the
      force-controlled subspace; motion stiffness is removed along them.
    * ``force_n``: desired force along each of ``force_directions`` (N), same length.
    * ``envelope``: limits the robot enforces on this command (it clamps and reports).
    """

    tcp_target: Pose
    stiffness: tuple[float, float, float, float, float, float] = (
        800.0,
        800.0,
        800.0,
        60.0,
        60.0,
        60.0,
    )
    force_directions: list[Vec3] = Field(default_factory=list, max_length=3)
    force_n: list[float] = Field(default_factory=list, max_length=3)
    gripper: GripperCommand = GripperCommand()
    envelope: SafetyEnvelope = SafetyEnvelope()

    @model_validator(mode="after")
    def _force_lengths(self) -> RobotCommand:
        if len(self.force_directions) != len(self.force_n):
            raise ValueError(
                f"force_n: {len(self.force_n)} values for "
                f"{len(self.force_directions)} force_directions; give one force per direction"
            )
        return self


class RobotState(Model):
    """What the robot reports: joints, TCP pose/twist, F/T reading, gripper.

    * ``time_s``: robot clock (simulated time in lockstep mode).
    * ``tcp_twist``: linear (m/s) then angular (rad/s) velocity, base frame.
    * ``wrench``: force (N) then torque (N·m) the environment exerts on the tool, measured by
      the wrist F/T sensor and expressed at the TCP in the base frame.
    * ``gripper_width_m``: distance between the fingers; ``holding``: closed on something.
    * ``violations``: envelope limits hit since the previous state (clamped, not executed).
    """

    time_s: float
    joint_positions: list[float]
    joint_velocities: list[float]
    tcp_pose: Pose
    tcp_twist: tuple[float, float, float, float, float, float] = (0.0,) * 6
    wrench: tuple[float, float, float, float, float, float] = (0.0,) * 6
    gripper_width_m: float = 0.0
    holding: bool = False
    violations: list[str] = Field(default_factory=list)
    mode: Literal["lockstep", "realtime"] = "lockstep"


class StepRequest(Model):
    """Lockstep: apply ``command`` for ``duration_s`` of robot time, then report the state."""

    command: RobotCommand
    duration_s: float = Field(gt=0, le=1.0)


SensingCondition = Literal["ideal", "realistic"]
RegroundingMode = Literal["off", "subtask"]
"""When the executor re-grounds a running program: never, or at every subtask boundary."""
"""How the simulator senses its world (DESIGN §8): ``ideal`` (fixed camera, exact depth,
renderer segments; regression) or ``realistic`` (camera pose and calibration error, depth
noise and holes, a detector's segments and labels, clutter, wide placements)."""


SEED_MAX = 2**32 - 1
"""The largest world seed (seeds are unsigned 32-bit numbers, as MuJoCo's and NumPy's)."""


class ResetRequest(Model):
    """Reset the robot's world to a task scene and seed (the simulator rebuilds it).

    ``condition`` selects the simulator's sensing condition and ``perturbation`` a scripted
    disturbance (:mod:`common.contracts.perturbations`); a real arm ignores both.
    """

    scene: str
    seed: int = Field(default=0, ge=0, le=SEED_MAX)
    run_id: str | None = None
    condition: SensingCondition = "ideal"
    perturbation: str | None = None


class ResetReply(Model):
    """The state right after a reset."""

    robot_state: RobotState
    scene: str
    seed: int


class EvaluateRequest(Model):
    """Ask a robot that can measure success (the simulator) to evaluate the run's task now."""

    run_id: str
    execution_version: Version
