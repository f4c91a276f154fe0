"""The blueprint that lays a run's recording out in the viewer.

Left: the 3D scene (point cloud, camera, keypoints, axes, the arm, TCP and its path) over the camera
image with the keypoints, the depth and the segmentation. Right: a tab per text document
(the run, then every version of every stage), the time series (forces, controller errors,
step/gripper/success, step log), and the evaluation.
"""

from __future__ import annotations

from collections.abc import Iterable

import rerun.blueprint as rrb

from common.contracts.stages import Stage
from services.viz import entities as ent

WORKSPACE_CENTRE_M = (0.5, 0.0, 0.05)
WORKSPACE_EYE_M = (-0.25, -0.75, 0.85)
"""The 3D view opens on the table in front of the robot (base frame, m), seen from behind
and beside the robot's base, instead of on the whole cloud from far away."""


def _image_view(name: str, *layers: str) -> rrb.Spatial2DView:
    return rrb.Spatial2DView(
        name=name,
        origin=ent.CAMERA,
        contents=[*(f"+ {layer}" for layer in layers), f"+ {ent.IMAGE_KEYPOINTS}/**"],
    )


def _documents(documents: Iterable[tuple[Stage, int]], error_stages: Iterable[Stage]) -> rrb.Tabs:
    views: list[rrb.View] = [
        rrb.TextDocumentView(name="run", origin=ent.RUN, contents=[f"+ {ent.RUN}"])
    ]
    for stage, version in documents:
        path = ent.stage_document(stage, version)
        views.append(rrb.TextDocumentView(name=f"{stage} v{version}", origin=path))
    for stage in error_stages:
        views.append(rrb.TextDocumentView(name=f"{stage} errors", origin=ent.stage_errors(stage)))
    return rrb.Tabs(*views, name="stages", active_tab=len(views) - 1 if views else None)


def _series() -> rrb.Tabs:
    return rrb.Tabs(
        rrb.TimeSeriesView(name="force (N)", origin="execution/force"),
        rrb.TimeSeriesView(name="controller errors", origin=ent.ERRORS),
        rrb.TimeSeriesView(
            name="step · gripper · success",
            contents=[f"+ {ent.STEP}", f"+ {ent.GRIPPER_WIDTH}", f"+ {ent.SUCCESS}"],
        ),
        rrb.TextLogView(name="steps", origin=ent.STEP_EVENTS),
        name="execution",
    )


def blueprint(
    documents: Iterable[tuple[Stage, int]],
    error_stages: Iterable[Stage] = (),
    timeline: str | None = None,
) -> rrb.Blueprint:
    """The layout for a run with these (stage, version) documents; ``timeline`` is the one
    the time panel starts on (the latest execution's)."""
    scene = rrb.Spatial3DView(
        name="scene (base frame)",
        origin="/",
        contents=[f"+ /{ent.SCENE}/**", "+ /grounding/**", "+ /robot/**"],
        eye_controls=rrb.EyeControls3D(
            position=WORKSPACE_EYE_M, look_target=WORKSPACE_CENTRE_M, eye_up=(0.0, 0.0, 1.0)
        ),
    )
    images = rrb.Horizontal(
        _image_view("camera + keypoints", ent.RGB),
        _image_view("depth", ent.DEPTH),
        _image_view("segmentation", ent.RGB, ent.SEGMENTATION),
    )
    left = rrb.Vertical(scene, images, row_shares=[3, 2])
    right = rrb.Vertical(
        _documents(documents, error_stages),
        _series(),
        rrb.TextDocumentView(
            name="evaluation", origin=ent.EVALUATION, contents=[f"+ {ent.EVALUATION}"]
        ),
        row_shares=[3, 3, 1],
    )
    parts: list[rrb.BlueprintPart] = [rrb.Horizontal(left, right, column_shares=[3, 2])]
    if timeline is not None:
        parts.append(rrb.TimePanel(timeline=timeline))
    return rrb.Blueprint(*parts, collapse_panels=False)
