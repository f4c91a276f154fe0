"""Structured edits patch exactly what they name and validate the result."""

from __future__ import annotations

import pytest

from common.contracts.errors import ValidationFailedError
from common.lib.edits import apply_edit
from tests.support import samples


def parameters():
    return samples.all_samples()["ParameterAssignment"]


def test_parameter_by_name_with_si_default_and_explicit_unit():
    lifted = samples.lifted_skill()
    edited = apply_edit(parameters(), {"hover_height": "0.2"}, lifted=lifted)
    assert (edited.values["hover_height"].value, edited.values["hover_height"].unit) == (0.2, "m")
    edited = apply_edit(parameters(), {"$hover_height": "25 cm"}, lifted=lifted)
    assert (edited.values["hover_height"].value, edited.values["hover_height"].unit) == (25, "cm")
    assert edited.values["offsets"] == parameters().values["offsets"]  # untouched


def test_unknown_parameter_lists_the_known_ones():
    with pytest.raises(
        ValidationFailedError,
        match=r"unknown parameter 'hover_hight'.*"
        "hover_height",
    ):
        apply_edit(parameters(), {"hover_hight": "0.2"}, lifted=samples.lifted_skill())


def test_grounding_keypoint_and_axis_edits():
    grounding = samples.grounding_sample()
    edited = apply_edit(
        grounding,
        {"ball_body_center": "0.5, -0.1, 0.04", "surface_normal(board_surface_center)": "0,0,2"},
    )
    kp = edited.keypoints["ball_body_center"]
    assert kp.position == (0.5, -0.1, 0.04) and kp.object == "ball"
    assert kp.evidence.method == "edit"
    assert edited.axes["surface_normal(board_surface_center)"].vector == (0.0, 0.0, 1.0)
    with pytest.raises(ValidationFailedError, match="three numbers"):
        apply_edit(grounding, {"ball_body_center": "0.5, 0.1"})


def test_dotted_path_edit_is_validated():
    decomposition = samples.decomposition()
    edited = apply_edit(decomposition, {"subtasks.1.description": "close firmly"})
    assert edited.subtasks[1].description == "close firmly"
    assert edited.subtasks[0] == decomposition.subtasks[0]
    lifted = apply_edit(samples.lifted_skill(), {"steps.0.controllers.1.offset": "0.05"})
    assert lifted.steps[0].controllers[1].offset == 0.05
    with pytest.raises(ValidationFailedError, match="no field 'stepz'"):
        apply_edit(samples.lifted_skill(), {"stepz.0.subtask": "x"})
    with pytest.raises(ValidationFailedError, match="makes the LiftedSkill invalid"):
        apply_edit(samples.lifted_skill(), {"steps.0.controllers.0.axis": '"ball_body_center"'})
