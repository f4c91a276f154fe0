"""The arm as its model in the 3D view, moving with the recorded joint states.

:class:`ArmModel` reads the robot's description (MJCF or URDF, the file the simulator and
the controller are built from) with pinocchio: its visual geometry (boxes, capsules,
cylinders, spheres) and the chain that places each piece for given joint positions. An
execution's samples (:class:`~common.contracts.outcome.Trajectory` ``joint_positions`` and
``gripper_width_m``) become one columnar ``Transform3D`` send per piece on the execution's
timeline, under ``robot/arm/<piece>`` in the base frame; each piece's shape is logged once
per timeline, at its first sample, so that the arm shows only where it has a pose.

Joints: the robot reports its arm joints in the model's order; the model's joints beyond
those are the gripper's, each at half the reported jaw opening (a parallel gripper's
fingers slide symmetrically).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import pinocchio as pin
import rerun as rr

from common.contracts.errors import ConfigError
from common.contracts.outcome import Trajectory
from services.viz import entities as ent

SIMULATED_ARM = Path(__file__).resolve().parents[1] / "sim_robot" / "assets" / "ur5e_gripper.xml"
"""The simulated UR5e's description: the arm shown when ``viz.robot_description`` is unset."""


@dataclass(frozen=True)
class _Piece:
    """One visual geometry of the arm: its entity path and its shape as a rerun archetype
    in the piece's own frame."""

    path: str
    shape: rr.AsComponents
    index: int
    """Its index in the model's geometry."""


class ArmModel:
    """The arm's kinematic chain and visual geometry, from a robot description file."""

    def __init__(self, description: Path) -> None:
        description = Path(description)
        if not description.is_file():
            raise ConfigError(
                f"robot description {description} does not exist",
                hint="set viz.robot_description to the arm's URDF or MJCF file",
            )
        try:
            if description.suffix == ".urdf":
                self.model = pin.buildModelFromUrdf(str(description))
                self.geometry = pin.buildGeomFromUrdf(
                    self.model, str(description), pin.GeometryType.VISUAL
                )
            else:
                self.model = pin.buildModelFromMJCF(str(description))
                self.geometry = pin.buildGeomFromMJCF(
                    self.model, str(description), pin.GeometryType.VISUAL
                )
        except (RuntimeError, ValueError) as exc:
            raise ConfigError(
                f"cannot read the robot description {description}: {exc}",
                hint="viz.robot_description must be a URDF (.urdf) or MJCF (.xml) file",
            ) from exc
        self.data = self.model.createData()
        self.geometry_data = pin.GeometryData(self.geometry)
        self.pieces = [
            piece
            for index, obj in enumerate(self.geometry.geometryObjects)
            if (piece := _piece(obj, index)) is not None
        ]

    def configurations(self, samples: Trajectory) -> np.ndarray | None:
        """(N, nq) model configurations of the samples; None when they carry no joints or
        more than the model has."""
        joints = samples.joint_positions
        if joints is None or len(joints) == 0 or joints.shape[1] > self.model.nq:
            return None
        q = np.zeros((len(joints), self.model.nq))
        q[:, : joints.shape[1]] = joints
        q[:, joints.shape[1] :] = np.asarray(samples.gripper_width_m)[:, None] / 2
        return q

    def placements(self, q: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Entity path → ((N, 3) translations m, (N, 4) quaternions x, y, z, w) of every
        piece at the configurations ``q`` (N, nq), base frame."""
        n = len(q)
        out = {p.path: (np.empty((n, 3)), np.empty((n, 4))) for p in self.pieces}
        for row, configuration in enumerate(q):
            pin.forwardKinematics(self.model, self.data, configuration)
            pin.updateGeometryPlacements(self.model, self.data, self.geometry, self.geometry_data)
            for piece in self.pieces:
                placement = self.geometry_data.oMg[piece.index]
                out[piece.path][0][row] = placement.translation
                out[piece.path][1][row] = pin.Quaternion(placement.rotation).coeffs()
        return out

    def frame_position(self, name: str, q: np.ndarray) -> np.ndarray:
        """Position (m, base frame) of the model's frame ``name`` at configuration ``q``."""
        frame = self.model.getFrameId(name)
        if frame >= self.model.nframes:
            raise ConfigError(f"the robot description has no frame {name!r}")
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.array(self.data.oMf[frame].translation)

    def log(
        self,
        rec: rr.RecordingStream,
        samples: Trajectory,
        timeline: str,
        *,
        first: bool,
        keep: np.ndarray | None = None,
    ) -> None:
        """Send the arm's poses of ``samples`` (rows where ``keep``) on ``timeline``;
        ``first``: the timeline has no arm yet, so the pieces' shapes are logged at the
        first time sent."""
        q = self.configurations(samples)
        if q is None:
            return
        time_s = np.asarray(samples.time_s, dtype=np.float64)
        if keep is not None:
            q, time_s = q[keep], time_s[keep]
        if len(q) == 0:
            return
        if first:
            rec.set_time(timeline, duration=float(time_s[0]))
            for piece in self.pieces:
                rec.log(piece.path, piece.shape)
            rec.reset_time()
        for path, (translations, quaternions) in self.placements(q).items():
            rec.send_columns(
                path,
                indexes=[rr.TimeColumn(timeline, duration=time_s)],
                columns=rr.Transform3D.columns(translation=translations, quaternion=quaternions),
            )


def _piece(obj: pin.GeometryObject, index: int) -> _Piece | None:
    """The rerun shape of one pinocchio geometry (None for a kind it does not draw)."""
    geometry, colour = obj.geometry, _colour(obj.meshColor)
    kind = type(geometry).__name__
    if kind == "Box":
        shape: rr.AsComponents = rr.Boxes3D(
            half_sizes=[geometry.halfSide], colors=colour, fill_mode="solid"
        )
    elif kind == "Capsule":  # rerun's capsule runs from its origin up z; coal's is centred
        shape = rr.Capsules3D(
            lengths=[2 * geometry.halfLength],
            radii=[geometry.radius],
            translations=[[0.0, 0.0, -geometry.halfLength]],
            colors=colour,
        )
    elif kind == "Cylinder":
        shape = rr.Cylinders3D(
            lengths=[2 * geometry.halfLength], radii=[geometry.radius], colors=colour
        )
    elif kind == "Sphere":
        shape = rr.Ellipsoids3D(
            half_sizes=[[geometry.radius] * 3], colors=colour, fill_mode="solid"
        )
    else:
        return None
    return _Piece(f"{ent.ARM}/{ent.part(obj.name)}", shape, index)


def _colour(rgba: np.ndarray) -> tuple[int, int, int, int]:
    return tuple(round(255 * float(c)) for c in np.clip(rgba, 0.0, 1.0))  # type: ignore[return-value]


@lru_cache(maxsize=4)
def load_arm(description: Path | None) -> ArmModel:
    """The arm of ``description`` (None: :data:`SIMULATED_ARM`), read once per process."""
    return ArmModel(description or SIMULATED_ARM)
