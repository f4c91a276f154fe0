"""Entity paths and timelines of a run's recording (STYLE.md: paths mirror the pipeline).

::

    scene/camera                 T_base_camera + pinhole (OpenCV optical: x right, y down)
    scene/camera/rgb|depth|segmentation
    scene/camera/keypoints/<name>   grounded keypoints projected on the image (px)
    scene/points                 point cloud from depth, base frame (m)
    scene/objects                the scene facts: each measured object's box, base frame (m)
    grounding/keypoints/<name>   grounded keypoints, base frame (m)
    grounding/axes/<name>        grounded axes as arrows from their keypoint or the TCP
    robot/capture_tcp            TCP pose when the observation was taken
    robot/tcp                    TCP pose over robot time (Transform3D)
    robot/tcp_trajectory         TCP path of an execution (line strip)
    robot/arm/<piece>            the arm's visual geometry, posed from the joint states
    execution/force/{measured,commanded}/{x,y,z}   N, base frame
    execution/step               active step index; execution/step_events names the steps
    execution/gripper_width      m
    execution/errors/<step>/<index:type>           controller error (m, rad or N)
    stages/<stage>/v<version>    text document of each version; stages/<stage>/errors
    run                          the run at a glance
    evaluation                   latest verdict (text); evaluation/success 1/0 per execution

Feature names and controller labels keep their exact text: each path part is escaped with
rerun's own escaping, so ``surface_normal(board_center)`` stays readable in the viewer.
"""

from __future__ import annotations

import rerun as rr

from common.contracts.stages import Stage

SCENE = "scene"
CAMERA = "scene/camera"
RGB = "scene/camera/rgb"
DEPTH = "scene/camera/depth"
SEGMENTATION = "scene/camera/segmentation"
IMAGE_KEYPOINTS = "scene/camera/keypoints"
POINTS = "scene/points"
OBJECTS = "scene/objects"
KEYPOINTS = "grounding/keypoints"
REGROUNDED = "grounding/regrounded"
AXES = "grounding/axes"
CAPTURE_TCP = "robot/capture_tcp"
TCP = "robot/tcp"
TCP_TRAJECTORY = "robot/tcp_trajectory"
ARM = "robot/arm"
FORCE_MEASURED = "execution/force/measured"
FORCE_COMMANDED = "execution/force/commanded"
STEP = "execution/step"
STEP_EVENTS = "execution/step_events"
GRIPPER_WIDTH = "execution/gripper_width"
ERRORS = "execution/errors"
STAGES = "stages"
RUN = "run"
EVALUATION = "evaluation"
SUCCESS = "evaluation/success"

AXIS_NAMES = ("x", "y", "z")
TIMELINE_PREFIX = "robot_time_v"
"""Execution data of execution version k lives on timeline ``robot_time_v<k>`` (robot time, s):
attempts share entity paths, and the viewer shows one attempt per selected timeline."""


def part(name: str) -> str:
    """One entity-path part holding ``name`` verbatim (rerun-escaped)."""
    return rr.escape_entity_path_part(name)


def keypoint(name: str) -> str:
    """3D entity of a grounded keypoint."""
    return f"{KEYPOINTS}/{part(name)}"


def regrounded_keypoint(name: str) -> str:
    """3D entity of a keypoint as a re-grounding while the program ran found it (on the
    execution's robot-time timeline, beside the first grounding's :func:`keypoint`)."""
    return f"{REGROUNDED}/{part(name)}"


def image_keypoint(name: str) -> str:
    """2D entity of a grounded keypoint on the camera image."""
    return f"{IMAGE_KEYPOINTS}/{part(name)}"


def axis(name: str) -> str:
    """Arrow entity of a grounded axis."""
    return f"{AXES}/{part(name)}"


def controller_error(label: str) -> str:
    """Error series of a controller label ``"<step>/<index>:<type>"``; '/' nests the path."""
    return "/".join([ERRORS, *(part(p) for p in label.split("/") if p)])


def stage_document(stage: Stage, version: int) -> str:
    """Text document of one artifact version."""
    return f"{STAGES}/{stage}/v{version}"


def stage_errors(stage: Stage) -> str:
    """Text document listing the failures of one stage."""
    return f"{STAGES}/{stage}/errors"


def timeline(execution_version: int) -> str:
    """Robot-time timeline of one execution version."""
    return f"{TIMELINE_PREFIX}{execution_version}"
