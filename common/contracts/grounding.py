"""The Vision Module's output: metric values for every feature a lifted skill requests."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator

from common.contracts.base import Model, Vec3
from common.contracts.features import parse_feature

GroundingMethod = Literal[
    "geometric",  # segment labels + point-cloud geometry (embedded default)
    "vlm_pointing",  # pixel from a VLM, lifted with depth
    "derived",  # computed from other grounded features (along, crossprod, negation)
    "normal_fit",  # open3d normal estimation around a keypoint
    "edge_fit",  # principal direction of edge points near a keypoint
    "robot_state",  # end-effector features at capture time
    "fixed",  # world axes
    "edit",  # set by a person through a structured edit
]


class Evidence(Model):
    """Why a feature got its value, so that a person can check it."""

    method: GroundingMethod
    pixel: tuple[float, float] | None = Field(default=None, description="(u, v) in pixels")
    segment_id: int | None = None
    segment_label: str | None = None
    n_points: int = 0
    note: str = ""
    observation: int | None = Field(
        default=None,
        description="version of the observation the value was measured in, when it is not "
        "the grounding's own (a re-grounding kept it from an earlier view)",
    )


class GroundedKeypoint(Model):
    """A keypoint's position (m, base frame) and the object it lies on (None for eef)."""

    position: Vec3
    object: str | None = None
    evidence: Evidence


class GroundedAxis(Model):
    """A unit direction (base frame) and the object it belongs to, if any."""

    vector: Vec3
    object: str | None = None
    evidence: Evidence

    @field_validator("vector")
    @classmethod
    def _unit(cls, value: Vec3) -> Vec3:
        norm = sum(c * c for c in value) ** 0.5
        if not 0.999 <= norm <= 1.001:
            raise ValueError(f"axis vector must be unit length, got norm {norm:.4f}")
        return value


def _triple(values: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{c:.3f}" for c in values) + ")"


def _canonical_keys(mapping: dict) -> dict:
    return {str(parse_feature(name)): value for name, value in mapping.items()}


class Grounding(Model):
    """Every requested keypoint → point, every requested axis → unit vector.

    Keys are canonical feature texts (``ball_body_center``, ``surface_normal(board_top_center)``).
    """

    kind: Literal["grounding"] = "grounding"
    keypoints: dict[str, GroundedKeypoint] = Field(default_factory=dict)
    axes: dict[str, GroundedAxis] = Field(default_factory=dict)
    goals_met: list[str] = Field(
        default_factory=list,
        description="re-groundings: the remaining subtasks whose goal this view shows holds",
    )

    _canonical_kp = field_validator("keypoints")(classmethod(lambda cls, v: _canonical_keys(v)))
    _canonical_ax = field_validator("axes")(classmethod(lambda cls, v: _canonical_keys(v)))

    def summary(self, detail: bool = False) -> str:
        """Counts; ``detail``: every keypoint (m, base frame) and axis with its method."""
        if not detail:
            return f"{len(self.keypoints)} keypoints, {len(self.axes)} axes"
        lines = [
            f"{k} → {_triple(v.position)} [{v.evidence.method}]"
            for k, v in sorted(self.keypoints.items())
        ]
        lines += [
            f"{k} → {_triple(v.vector)} [{v.evidence.method}]" for k, v in sorted(self.axes.items())
        ]
        return "\n".join(lines)
