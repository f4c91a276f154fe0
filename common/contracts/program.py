"""The compiler's output: a validated, fully numeric program (a typed IR, never code).

Controllers reference features by canonical text; ``features`` holds the numeric value of
each at grounding time. The executor re-evaluates derived features and features on a grasped
object every tick from these values and the robot state.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from common.contracts.base import Model, Vec3
from common.contracts.controllers import Controller
from common.contracts.features import FeatureText
from common.contracts.robot import SafetyEnvelope


class ProgramFeature(Model):
    """A feature definition with its grounded value (point in m, or unit vector; base frame)."""

    definition: FeatureText
    value: Vec3 | None = Field(default=None, description="None for eef/world features")
    object: str | None = None


class ProgramStep(Model):
    """One step: grounded controllers (priority order), timing and speed limit."""

    name: str
    controllers: list[Controller] = Field(min_length=1)
    duration_s: float = Field(gt=0)
    timeout_s: float = Field(gt=0)
    max_speed_mps: float = Field(gt=0)

    @model_validator(mode="after")
    def _grounded(self) -> ProgramStep:
        for index, controller in enumerate(self.controllers):
            if not controller.is_grounded():
                names = ", ".join(f"${n}" for n in controller.placeholders())
                raise ValueError(
                    f"step {self.name!r} controller {index} ({controller.type}) still has "
                    f"placeholders {names}; a program must be fully numeric"
                )
        if self.timeout_s < self.duration_s:
            raise ValueError(f"step {self.name!r}: timeout_s must be ≥ duration_s")
        return self


class Program(Model):
    """The executable program for one run on one robot."""

    kind: Literal["program"] = "program"
    steps: list[ProgramStep] = Field(min_length=1)
    features: dict[str, ProgramFeature]
    envelope: SafetyEnvelope
    rendering: str = Field(description="human-readable script-like listing of the program")

    @model_validator(mode="after")
    def _features_known(self) -> Program:
        for step in self.steps:
            for controller in step.controllers:
                for feature in controller.features():
                    if str(feature) not in self.features:
                        raise ValueError(
                            f"step {step.name!r}: {controller.type} reads {feature}, "
                            "which is not in the program's feature table"
                        )
        return self

    def summary(self, detail: bool = False) -> str:
        """Counts; ``detail``: the compiler's human-readable rendering."""
        return (
            self.rendering if detail else f"{len(self.steps)} steps, {len(self.features)} features"
        )
