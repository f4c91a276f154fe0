"""The compiler: lifted skill + parameters + grounding → a validated, fully numeric Program.

``compile_program`` is pure and deterministic: the same inputs give a byte-identical
``codec.encode(program)`` (sorted feature table, floats rounded to a fixed precision, no
time or dict-order dependence). It is

* **complete** — every placeholder has a value in the unit its declaration allows and the
  quantity its field expects (:mod:`.parameters`); every feature is grounded
  (:mod:`.feature_table`);
* **safe** — step speeds ≤ the envelope's ``max_speed_mps``, every ``|force|`` ≤
  ``max_force_n``, every target a position controller or DMP drives to inside the workspace
  box (:mod:`.plan`), DMP peak speeds ≤ the step's speed. A violation is a
  :class:`~common.contracts.errors.SafetyViolationError` naming the step, the controller, the value
  and the limit;
* **sane** — each controller kind's own rule (positive radii/heights, AxisAlign without
  ``about`` only with angle 0), control axes the robot can turn (not world axes).

Defaults: a step's speed is :data:`DEFAULT_SPEED_MPS` (capped by the envelope). Its duration
is ``max(MIN_DURATION_S, 1.875·path/speed, 1.875·turn/ω)`` rounded up to 0.1 s — 1.875 is the
peak-to-mean speed ratio of the minimum-jerk profile, ``ω`` = :data:`NOMINAL_ANGULAR_RADPS`
(capped by the envelope), ``path``/``turn`` from the compile-time walk (:mod:`.plan`) —
and never less than a DMP needs to stay under the speed. ``timeout_s = 2·duration + 5 s``.
"""

from __future__ import annotations

import math

import numpy as np

from common.contracts.controllers import ControllerBase
from common.contracts.errors import SafetyViolationError, ValidationFailedError
from common.contracts.features import is_keypoint
from common.contracts.grounding import Grounding
from common.contracts.program import Program, ProgramFeature, ProgramStep
from common.contracts.robot import SafetyEnvelope
from common.contracts.skill import LiftedSkill, LiftedStep, ParameterAssignment
from common.lib.control.features import FeatureState
from common.lib.control.library import controller_label
from services.compiler.feature_table import build_feature_table
from services.compiler.parameters import (
    convert_parameters,
    ground_controller,
    rounded,
    step_value,
)
from services.compiler.plan import Planner, StepPlan
from services.compiler.render import render_program

DEFAULT_SPEED_MPS = 0.15
MIN_DURATION_S = 1.0
NOMINAL_ANGULAR_RADPS = 0.8
PEAK_TO_MEAN = 1.875
DMP_SPEED_MARGIN = 0.8
"""A default duration keeps a DMP's peak speed at this fraction of the step's speed."""


def _axis_text(point: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in point) + ")"


def _check_controller(spec: ControllerBase, where: str, table: FeatureState) -> None:
    problem = spec.check()
    if problem is not None:
        raise ValidationFailedError(f"{where}: {problem}", cause="lifted_skill")
    control = getattr(spec, "control", None)
    world_fixed = (
        control is not None
        and not is_keypoint(control)
        and not table.objects_of(control)
        and not table.moves_with_robot(control)
    )
    if world_fixed:
        raise ValidationFailedError(
            f"{where}: control axis {control} is fixed in the world; the robot can only "
            "turn an eef axis (eef_x, eef_y, eef_z) or an axis of an object it holds",
            cause="lifted_skill",
        )


def _check_turn(spec: ControllerBase, where: str, envelope: SafetyEnvelope) -> None:
    """A waypoint list may turn the gripper at most ``max_step_turn_rad`` within one step."""
    angles = getattr(spec, "angles", None) if spec.type == "AxisWaypoint" else None
    if not angles:
        return
    peak = max(abs(a) for a in angles)
    if peak > envelope.max_step_turn_rad:
        raise SafetyViolationError(
            f"{where}: turning {peak:.2f} rad in one step exceeds max_step_turn_rad "
            f"{envelope.max_step_turn_rad:.2f} rad (the wrist's range); turn in strokes of at "
            "most that, opening the gripper and turning back between them",
            cause="parameters",
        )


def _check_safety(plan: StepPlan, where: str, envelope: SafetyEnvelope) -> None:
    for label, force in plan.forces:
        if force > envelope.max_force_n:
            raise SafetyViolationError(
                f"{where} [{label}]: force {force:.1f} N exceeds max_force_n "
                f"{envelope.max_force_n:.1f} N",
                cause="parameters",
            )
    low, high = envelope.workspace_min_m, envelope.workspace_max_m
    for label, point in plan.targets:
        for i, axis in enumerate("xyz"):
            if not low[i] <= point[i] <= high[i]:
                bound = f"< {low[i]:.3f}" if point[i] < low[i] else f"> {high[i]:.3f}"
                raise SafetyViolationError(
                    f"{where} [{label}]: target {_axis_text(point)} m is outside the workspace: "
                    f"{axis} {point[i]:.3f} {bound} m",
                    cause="parameters",
                )


def _speed(value: float | None, where: str, envelope: SafetyEnvelope) -> float:
    if value is None:
        return min(DEFAULT_SPEED_MPS, envelope.max_speed_mps)
    if value <= 0.0:
        raise ValidationFailedError(
            f"{where}: speed must be > 0 m/s, got {value}", cause="parameters"
        )
    if value > envelope.max_speed_mps:
        raise SafetyViolationError(
            f"{where}: speed {value:.3f} m/s exceeds max_speed_mps {envelope.max_speed_mps:.3f}",
            cause="parameters",
        )
    return value


def _duration(
    value: float | None, plan: StepPlan, speed: float, where: str, envelope: SafetyEnvelope
) -> float:
    dmp_need = {label: peak / speed for label, peak in plan.dmp_peak_speed.items()}
    if value is None:
        omega = min(NOMINAL_ANGULAR_RADPS, envelope.max_angular_speed_radps)
        needed = max(
            MIN_DURATION_S,
            PEAK_TO_MEAN * plan.path_m / speed,
            PEAK_TO_MEAN * plan.turn_rad / omega,
            *(need / DMP_SPEED_MARGIN for need in dmp_need.values()),
        )
        return math.ceil(needed * 10.0 - 1e-9) / 10.0
    if value <= 0.0:
        raise ValidationFailedError(
            f"{where}: duration must be > 0 s, got {value}", cause="parameters"
        )
    for label, need in sorted(dmp_need.items()):
        if value < need:
            raise SafetyViolationError(
                f"{where} [{label}]: the trajectory peaks at {need * speed / value:.3f} m/s over "
                f"{value:.1f} s, above the step's max speed {speed:.3f} m/s; give a duration "
                f"≥ {math.ceil(need * 10.0) / 10.0:.1f} s",
                cause="parameters",
            )
    return value


def _compile_step(
    index: int,
    lifted_step: LiftedStep,
    *,
    lifted: LiftedSkill,
    values: dict,
    planner: Planner,
    envelope: SafetyEnvelope,
) -> ProgramStep:
    where = f"step {index} {lifted_step.subtask!r}"
    controllers, labels = [], []
    for number, spec in enumerate(lifted_step.controllers, 1):
        label = controller_label(number, spec)
        grounded = ground_controller(lifted, spec, values, f"{where} [{label}]")
        _check_controller(grounded, f"{where} [{label}]", planner.features)
        _check_turn(grounded, f"{where} [{label}]", envelope)
        controllers.append(grounded)
        labels.append(label)
    speed = _speed(
        step_value(lifted, lifted_step.speed, values, "step.speed", where), where, envelope
    )
    duration_given = step_value(lifted, lifted_step.duration, values, "step.duration", where)
    try:
        plan = planner.plan(labels, controllers)
    except ValidationFailedError as exc:
        raise ValidationFailedError(f"{where}: {exc.message}", cause="lifted_skill") from None
    _check_safety(plan, where, envelope)
    duration = _duration(duration_given, plan, speed, where, envelope)
    return ProgramStep(
        name=lifted_step.subtask,
        controllers=controllers,
        duration_s=rounded(duration),
        timeout_s=rounded(2.0 * duration + 5.0),
        max_speed_mps=rounded(speed),
    )


def compile_program(
    lifted: LiftedSkill,
    parameters: ParameterAssignment,
    grounding: Grounding,
    envelope: SafetyEnvelope | None = None,
) -> Program:
    """Compile a grounded skill into a :class:`Program` (see the module docstring).

    Raises :class:`~common.contracts.errors.ValidationFailedError` for
    incomplete or inconsistent input
    and :class:`~common.contracts.errors.SafetyViolationError` for input outside the envelope.
    """
    envelope = envelope or SafetyEnvelope()
    values = convert_parameters(lifted, parameters)
    table: dict[str, ProgramFeature] = build_feature_table(lifted, grounding)
    planner = Planner(table, grounding)
    steps = [
        _compile_step(index, step, lifted=lifted, values=values, planner=planner, envelope=envelope)
        for index, step in enumerate(lifted.steps, 1)
    ]
    program = Program(steps=steps, features=table, envelope=envelope, rendering="")
    program.rendering = render_program(program)
    return program
