"""The camera's reported pose checked against the work table it looks at.

A camera mount's calibration is off by a few millimetres and a few tenths of a degree; a
metre from the camera that lifts or tilts the scene by up to a centimetre, enough for the
fingers to close above a marker lying on the table. The robot stands on its work table,
whose surface lies at a height in the base frame measured when the cell is set up
(``RobotSettings.table_z_m``). The table's points, fitted with a plane, show how far the
reported pose tilts and lifts the scene: :func:`level_to_table` turns and lifts the camera
pose so that the fitted plane lies level at that height. The turn about the vertical and the
shift along the table stay as reported: a plane cannot tell them.
"""

from __future__ import annotations

import logging

import numpy as np

from common.contracts.observation import Observation
from common.lib.geometry import arrays_to_pose, pose_to_arrays, rotation_about
from common.lib.perception.normals import fit_plane, least_squares_plane
from common.lib.perception.pointcloud import backproject

log = logging.getLogger(__name__)

TABLE_BAND_M = 0.03
"""Table points within this of the stated height are fitted (m): the calibration's reach and
some, not a box standing on the table that the detector's mask leaked onto."""
SUBSAMPLE_PX = 3
"""Every this many pixels across and down are fitted: the table covers most of the image."""
MIN_TABLE_POINTS = 500
"""Fewer table points than this: too little of the table in view to check the pose against."""
PLANE_TOLERANCE_M = 0.008
"""Points within this of the RANSAC plane are its inliers (m): about 3 σ of the depth noise
a metre and a half away."""
MAX_TILT_RAD = np.radians(1.5)
MAX_LIFT_M = 0.03
"""A plane tilted or lifted further than this is not the calibration's error (a mount that far
off needs calibrating again); the pose is left as reported."""
NEGLIGIBLE_TILT_RAD = 1e-5
NEGLIGIBLE_LIFT_M = 1e-5
"""Smaller corrections are none: a view without calibration error keeps its pose."""


REFINE_ROUNDS = 2
TRIM_MADS = 3.0
"""The plane is refitted by least squares to the points within this many median absolute
deviations of the last fit (the table's front edge seen below its top, the foot of an
object, RANSAC's wide tolerance), :data:`REFINE_ROUNDS` times."""


def _refined(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(centre, upward unit normal) of the least-squares plane of ``points`` (N, 3), trimmed
    of outliers: RANSAC's plane through three of them is noisier."""
    keep = np.ones(len(points), dtype=bool)
    for _ in range(REFINE_ROUNDS + 1):
        centre, normal = least_squares_plane(points[keep])
        normal = normal if normal[2] > 0 else -normal
        residual = np.abs((points - centre) @ normal)
        spread = float(np.median(residual[keep]))
        keep = residual <= TRIM_MADS * 1.4826 * spread + 1e-9
    return centre, normal


def level_to_table(observation: Observation, table_z_m: float = 0.0) -> Observation:
    """``observation`` with its camera pose turned and lifted (base frame) so that the
    table's fitted plane lies level at ``table_z_m`` (m); unchanged when too little of the
    table is seen, the correction is negligible, or too large to be a calibration error."""
    ids = [sid for sid, name in observation.labels.items() if name == "table"]
    points = backproject(observation, SUBSAMPLE_PX)
    on_table = np.isin(observation.segmentation[::SUBSAMPLE_PX, ::SUBSAMPLE_PX], ids)
    table = points[on_table & np.isfinite(points[..., 2])]
    table = table[np.abs(table[:, 2] - table_z_m) <= TABLE_BAND_M]
    if len(table) < MIN_TABLE_POINTS:
        return observation
    camera = np.asarray(observation.camera_pose.position, dtype=float)
    plane = fit_plane(table, camera, tolerance_m=PLANE_TOLERANCE_M)
    if plane is None or len(plane.inliers) < MIN_TABLE_POINTS:
        return observation
    centre, normal = _refined(table[plane.inliers])
    tilt = float(np.arccos(np.clip(normal[2], -1.0, 1.0)))
    lift = table_z_m - float(centre[2])
    if tilt < NEGLIGIBLE_TILT_RAD and abs(lift) < NEGLIGIBLE_LIFT_M:
        return observation
    if tilt > MAX_TILT_RAD or abs(lift) > MAX_LIFT_M:
        log.warning(
            "the table seen %.1f mm off its height and tilted %.2f°: more than a calibration "
            "error, so the camera pose is left as reported (calibrate the camera again)",
            -lift * 1000,
            np.degrees(tilt),
        )
        return observation
    axis = np.cross(normal, [0.0, 0.0, 1.0])
    turn = rotation_about(axis, tilt) if np.linalg.norm(axis) > 1e-12 else np.eye(3)
    position, rotation = pose_to_arrays(observation.camera_pose)
    # about the table's centre in view: where the objects are, the shift along it is least
    position = turn @ (position - centre) + centre + np.array([0.0, 0.0, lift])
    pose = arrays_to_pose(position, turn @ rotation)
    return observation.model_copy(update={"camera_pose": pose})
