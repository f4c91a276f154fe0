"""The observation, the scene facts and the grounding as rerun entities: camera, images,
point cloud, measured objects' boxes, keypoints (3D and on the image) and axes.

Frames: the camera pose is T_base_camera in the OpenCV optical convention (x right, y down,
z forward); depth is metres along the optical axis, 0 where there is no return. Everything 3D
is logged in the robot base frame (= world, z up).
"""

from __future__ import annotations

import math

import numpy as np
import rerun as rr

from common.contracts.base import Pose
from common.contracts.errors import Gta2Error
from common.contracts.features import parse_feature
from common.contracts.grounding import Grounding
from common.contracts.observation import Observation
from common.contracts.scene import MeasuredScene
from services.viz import entities as ent

AXIS_ARROW_M = 0.1
"""Length of an axis arrow in the 3D view."""
KEYPOINT_RADIUS_M = 0.008
KEYPOINT_RADIUS_PX = 5.0
BACKGROUND_CLASS = 0
"""Segment id -1 (background) becomes class 0; segment id i becomes class i + 1."""


def _palette(index: int) -> tuple[int, int, int]:
    # Golden-angle hues: neighbouring segment ids get clearly different colours.
    hue = (index * 0.618033988749895) % 1.0
    rgb = np.clip(np.abs(((hue * 6.0 + np.array([0.0, 4.0, 2.0])) % 6.0) - 3.0) - 1.0, 0, 1)
    return tuple(int(80 + 175 * c) for c in rgb)  # type: ignore[return-value]


def annotation_context(labels: dict[int, str]) -> rr.AnnotationContext:
    """Class names and colours of the segments (class = segment id + 1; 0 = background)."""
    classes = [
        rr.ClassDescription(
            info=rr.AnnotationInfo(id=BACKGROUND_CLASS, label="background", color=(0, 0, 0, 0))
        )
    ]
    classes += [
        rr.ClassDescription(info=rr.AnnotationInfo(id=sid + 1, label=name, color=_palette(sid)))
        for sid, name in sorted(labels.items())
    ]
    return rr.AnnotationContext(classes)


def segmentation_classes(segmentation: np.ndarray) -> np.ndarray:
    """Segment ids (int32, -1 background) → rerun class ids (uint16, 0 background)."""
    return (np.clip(segmentation, -1, 65534) + 1).astype(np.uint16)


def depth_to_points(obs: Observation, max_points: int) -> tuple[np.ndarray, ...]:
    """Back-project the depth image into the base frame.

    Returns (points (N, 3) m base frame, colours (N, 3) uint8, class ids (N,) uint16) for the
    pixels with a depth return, on a regular pixel grid thinned so that N ≤ ``max_points``.
    """
    depth = obs.depth_m
    valid = int(np.count_nonzero(depth > 0))
    stride = max(1, int(np.ceil(np.sqrt(valid / max(max_points, 1)))))
    v, u = np.mgrid[0 : depth.shape[0] : stride, 0 : depth.shape[1] : stride]
    z = depth[v, u].astype(np.float64)
    keep = z > 0
    u, v, z = u[keep], v[keep], z[keep]
    k = obs.intrinsics
    camera = np.column_stack([(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z])
    transform = obs.camera_pose.matrix()
    points = camera @ transform[:3, :3].T + transform[:3, 3]
    classes = segmentation_classes(obs.segmentation[v, u])
    return points, obs.rgb[v, u], classes


def project_to_image(points_base: np.ndarray, obs: Observation) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (N, 2) (u, v) of base-frame points, and which lie in front of the camera."""
    transform = np.linalg.inv(obs.camera_pose.matrix())
    camera = np.asarray(points_base, dtype=np.float64).reshape(-1, 3) @ transform[:3, :3].T
    camera += transform[:3, 3]
    in_front = camera[:, 2] > 1e-6
    z = np.where(in_front, camera[:, 2], 1.0)
    k = obs.intrinsics
    pixels = np.column_stack([k.fx * camera[:, 0] / z + k.cx, k.fy * camera[:, 1] / z + k.cy])
    return pixels, in_front


def _transform(pose: Pose) -> rr.Transform3D:
    return rr.Transform3D(translation=pose.position, mat3x3=pose.rotation())


def log_observation(rec: rr.RecordingStream, obs: Observation, max_points: int) -> None:
    """Camera (pose + pinhole), RGB, depth, segmentation, point cloud, TCP at capture."""
    k = obs.intrinsics
    rec.log(ent.SCENE, annotation_context(obs.labels), static=True)
    rec.log(ent.CAMERA, _transform(obs.camera_pose), static=True)
    rec.log(
        ent.CAMERA,
        rr.Pinhole(
            image_from_camera=k.matrix(),
            resolution=[k.width, k.height],
            camera_xyz=rr.ViewCoordinates.RDF,
            image_plane_distance=0.15,
        ),
        static=True,
    )
    rec.log(ent.RGB, rr.Image(obs.rgb, color_model="RGB"), static=True)
    rec.log(ent.DEPTH, rr.DepthImage(obs.depth_m, meter=1.0), static=True)
    rec.log(
        ent.SEGMENTATION,
        rr.SegmentationImage(segmentation_classes(obs.segmentation), opacity=0.6),
        static=True,
    )
    points, colours, classes = depth_to_points(obs, max_points)
    # class ids name each point's segment on hover; colours stay the camera's
    cloud = rr.Points3D(points, colors=colours, class_ids=classes, radii=0.002, show_labels=False)
    rec.log(ent.POINTS, cloud, static=True)
    rec.log(ent.CAPTURE_TCP, _transform(obs.robot_state.tcp_pose), static=True)
    rec.log(ent.CAPTURE_TCP, rr.TransformAxes3D(axis_length=0.08), static=True)


def axis_anchor(name: str, grounding: Grounding, tcp: np.ndarray) -> np.ndarray:
    """Where an axis arrow starts: the first grounded keypoint its definition names
    (``surface_normal(k)`` → k), else the TCP (eef and world axes)."""
    try:
        keypoints = parse_feature(name).keypoints()
    except Gta2Error:
        keypoints = ()
    for keypoint in keypoints:
        grounded = grounding.keypoints.get(str(keypoint))
        if grounded is not None:
            return np.asarray(grounded.position, dtype=np.float64)
    return tcp


def log_grounding(
    rec: rr.RecordingStream, grounding: Grounding, obs: Observation | None
) -> list[str]:
    """Keypoints (3D, and on the image when the observation is known) and axis arrows.

    Returns the entity paths it logged (so that a live stream can clear ones that vanish).
    """
    logged: list[str] = []
    for name, kp in sorted(grounding.keypoints.items()):
        rec.log(
            ent.keypoint(name),
            rr.Points3D([kp.position], labels=[name], radii=KEYPOINT_RADIUS_M),
            static=True,
        )
        logged.append(ent.keypoint(name))
        if obs is None:
            continue
        pixels, in_front = project_to_image(np.asarray([kp.position]), obs)
        if in_front[0]:
            rec.log(
                ent.image_keypoint(name),
                rr.Points2D(pixels, labels=[name], radii=KEYPOINT_RADIUS_PX),
                static=True,
            )
            logged.append(ent.image_keypoint(name))
    tcp = np.asarray(obs.robot_state.tcp_pose.position) if obs is not None else np.zeros(3)
    for name, ax in sorted(grounding.axes.items()):
        origin = axis_anchor(name, grounding, tcp)
        vector = AXIS_ARROW_M * np.asarray(ax.vector, dtype=np.float64)
        rec.log(
            ent.axis(name),
            rr.Arrows3D(origins=[origin], vectors=[vector], labels=[name]),
            static=True,
        )
        logged.append(ent.axis(name))
    return logged


def log_scene_facts(rec: rr.RecordingStream, facts: MeasuredScene) -> None:
    """Each measured object as a box: its footprint rectangle from its underside to its top
    (base frame, m), labelled."""
    if not facts.objects:
        rec.log(ent.OBJECTS, rr.Clear(recursive=False), static=True)
        return
    centers, halves, turns = [], [], []
    for measured in facts.objects:
        footprint = measured.footprint
        x, y = footprint.center
        centers.append((x, y, 0.5 * (measured.underside_z + measured.top_z)))
        halves.append((*footprint.half, 0.5 * max(measured.top_z - measured.underside_z, 0.0)))
        (ax, ay), _ = footprint.axes
        turns.append(rr.RotationAxisAngle(axis=(0.0, 0.0, 1.0), radians=math.atan2(ay, ax)))
    rec.log(
        ent.OBJECTS,
        rr.Boxes3D(
            centers=centers,
            half_sizes=halves,
            rotation_axis_angles=turns,
            labels=[m.label for m in facts.objects],
        ),
        static=True,
    )
