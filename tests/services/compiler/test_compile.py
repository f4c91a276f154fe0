"""The compiler: deterministic, complete, safe, readable (services.compiler)."""

from __future__ import annotations

import copy
import hashlib
import math
import os
import subprocess
import sys

import pytest

from common.contracts import codec
from common.contracts.errors import SafetyViolationError, ValidationFailedError
from common.contracts.grounding import Evidence, GroundedAxis, Grounding
from common.contracts.skill import LiftedSkill, ParameterAssignment
from common.runtime.settings import REPO_ROOT
from services.compiler.compile import compile_program

EV = {"method": "geometric"}

LIFTED = {
    "steps": [
        {
            "subtask": "approach_ball",
            "controllers": [
                {
                    "type": "PosAlign",
                    "control": "eef_tcp",
                    "reference": "ball_body_center",
                    "axis": "world_z",
                    "offset": "$hover",
                },
                {
                    "type": "PosAlign",
                    "control": "eef_tcp",
                    "reference": "ball_body_center",
                    "axis": "world_x",
                },
                {
                    "type": "PosAlign",
                    "control": "eef_tcp",
                    "reference": "ball_body_center",
                    "axis": "world_y",
                },
                {"type": "AxisAlign", "control": "eef_z", "reference": "-world_z"},
                {"type": "GripperControl", "state": "open", "time": 0.0},
            ],
            "speed": "$speed",
        },
        {
            "subtask": "grasp_ball",
            "controllers": [
                {
                    "type": "PosWaypoint",
                    "control": "eef_tcp",
                    "reference": "ball_body_center",
                    "axis": "world_z",
                    "offsets": "$descent",
                },
                {"type": "GripperControl", "state": "close", "time": "$close_at"},
            ],
            "duration": "$grasp_time",
        },
        {
            "subtask": "wipe",
            "controllers": [
                {
                    "type": "ForceConstant",
                    "axis": "-surface_normal(board_surface_center)",
                    "force": "$press",
                },
                {
                    "type": "PosDMPSpiral",
                    "center": "board_surface_center",
                    "axis": "surface_normal(board_surface_center)",
                    "radius": "$radius",
                },
            ],
        },
    ],
    "parameters": [
        {"name": "hover", "quantity": "length"},
        {"name": "speed", "quantity": "speed"},
        {"name": "descent", "quantity": "length", "shape": "scalar_list"},
        {"name": "close_at", "quantity": "fraction"},
        {"name": "grasp_time", "quantity": "time"},
        {"name": "press", "quantity": "force"},
        {"name": "radius", "quantity": "length"},
    ],
}
VALUES = {
    "hover": {"value": 10, "unit": "cm"},
    "speed": {"value": 20, "unit": "cm/s"},
    "descent": {"value": [5, 0], "unit": "cm"},
    "close_at": {"value": 1, "unit": "1"},
    "grasp_time": {"value": 2500, "unit": "ms"},
    "press": {"value": 5, "unit": "N"},
    "radius": {"value": 4, "unit": "cm"},
}
GROUNDING = {
    "keypoints": {
        "ball_body_center": {"position": (0.5, 0.1, 0.03), "object": "ball", "evidence": EV},
        "board_surface_center": {"position": (0.55, -0.1, 0.01), "object": "board", "evidence": EV},
        "eef_tcp": {"position": (0.35, 0.0, 0.4), "evidence": {"method": "robot_state"}},
    },
    "axes": {
        "surface_normal(board_surface_center)": {
            "vector": (0.0, 0.0, 1.0),
            "object": "board",
            "evidence": {"method": "normal_fit"},
        }
    },
}


def compile_with(lifted=None, values=None, grounding=None, **kwargs):
    return compile_program(
        LiftedSkill.model_validate(lifted or LIFTED),
        ParameterAssignment(values=values or VALUES),
        Grounding.model_validate(grounding or GROUNDING),
        **kwargs,
    )


def edited(path, value, source=LIFTED):
    data = copy.deepcopy(source)
    target = data
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return data


def test_compiling_twice_gives_byte_identical_programs_whatever_the_input_order():
    first = codec.encode(compile_with())[0]
    assert codec.encode(compile_with())[0] == first
    reordered_values = dict(reversed(list(VALUES.items())))
    reordered_grounding = copy.deepcopy(GROUNDING)
    reordered_grounding["keypoints"] = dict(reversed(list(GROUNDING["keypoints"].items())))
    again = compile_with(values=reordered_values, grounding=reordered_grounding)
    assert codec.encode(again)[0] == first


def test_every_placeholder_becomes_an_si_number():
    program = compile_with()
    approach, grasp, wipe = program.steps
    assert approach.controllers[0].offset == pytest.approx(0.1)
    assert approach.max_speed_mps == pytest.approx(0.2)
    assert grasp.controllers[0].offsets == pytest.approx([0.05, 0.0])
    assert grasp.duration_s == pytest.approx(2.5)
    assert grasp.timeout_s == pytest.approx(2 * 2.5 + 5)
    assert wipe.controllers[0].force == pytest.approx(5.0)
    assert wipe.controllers[1].radius == pytest.approx(0.04)
    assert all(c.is_grounded() for s in program.steps for c in s.controllers)
    assert list(program.features) == sorted(program.features)
    assert program.features["-surface_normal(board_surface_center)"].value == (0.0, 0.0, -1.0)
    assert program.features["ball_body_center"].object == "ball"


def test_default_durations_grow_with_the_distance_to_travel():
    near = compile_with().steps[0].duration_s
    far_grounding = edited(["keypoints", "eef_tcp", "position"], (0.35, 0.4, 0.6), GROUNDING)
    far = compile_with(grounding=far_grounding).steps[0].duration_s
    path = math.dist((0.35, 0.0, 0.4), (0.5, 0.1, 0.13))
    assert near == pytest.approx(math.ceil(1.875 * path / 0.2 * 10) / 10)
    assert far > near
    assert compile_with().steps[2].duration_s > 1.0  # the spiral's own need


def test_the_rendering_lists_steps_and_controllers_with_their_numbers():
    text = compile_with().rendering
    assert "step 1 approach_ball  (duration " in text
    assert "timeout " in text and "max 0.20 m/s)" in text
    assert (
        "  [1] PosAlign(eef_tcp → ball_body_center @ (0.500, 0.100, 0.030), along world_z, "
        "offset 0.100 m)" in text
    )
    assert (
        "ForceConstant(along -surface_normal(board_surface_center) @ (0.000, 0.000, -1.000), "
        "5.0 N)" in text
    )
    assert "radius 0.040 m)" in text
    assert "GripperControl(close once the others converge)" in text
    assert "  ball_body_center = (0.500, 0.100, 0.030) m  [ball]" in text


@pytest.mark.parametrize(
    ("values", "match"),
    [
        ({k: v for k, v in VALUES.items() if k != "hover"}, r"missing values for \$hover"),
        (
            {**VALUES, "bogus": {"value": 1, "unit": "m"}},
            r"undeclared placeholders \$bogus; declared: \$hover, \$speed",
        ),
        (
            {**VALUES, "hover": {"value": 10, "unit": "N"}},
            r"\$hover: unit 'N' is not a unit of length; valid: m, cm, mm",
        ),
        (
            {**VALUES, "descent": {"value": 5, "unit": "cm"}},
            r"\$descent: expected a non-empty list",
        ),
        ({**VALUES, "close_at": {"value": 150, "unit": "%"}}, r"grasp_ball.*time"),
    ],
)
def test_bad_parameters_are_rejected_by_name(values, match):
    with pytest.raises(ValidationFailedError, match=match):
        compile_with(values=values)


def test_a_vector_offset_along_an_axis_is_rejected_after_substitution():
    lifted = edited(["parameters", 0, "shape"], "vector3")
    values = {**VALUES, "hover": {"value": [0, 0, 10], "unit": "cm"}}
    with pytest.raises(ValidationFailedError, match="with an axis the offset is a scalar"):
        compile_with(lifted=lifted, values=values)


def test_a_parameter_declared_as_another_quantity_than_its_field_is_rejected():
    lifted = edited(["parameters", 5, "quantity"], "length")
    with pytest.raises(
        ValidationFailedError,
        match=r"ForceConstant.force expects a force .* "
        r"\$press is declared as length",
    ):
        compile_with(lifted=lifted, values={**VALUES, "press": {"value": 5, "unit": "cm"}})


def test_features_missing_from_the_grounding_are_named_with_the_grounded_ones():
    grounding = copy.deepcopy(GROUNDING)
    del grounding["keypoints"]["ball_body_center"]
    with pytest.raises(ValidationFailedError) as error:
        compile_with(grounding=grounding)
    assert "features not in the grounding: ball_body_center" in str(error.value)
    assert "grounded: board_surface_center, eef_tcp, surface_normal(" in str(error.value)


def test_non_unit_axes_are_rejected():
    grounding = Grounding.model_validate(GROUNDING)
    grounding.axes["surface_normal(board_surface_center)"] = GroundedAxis.model_construct(
        vector=(0.0, 0.0, 0.5), object="board", evidence=Evidence(method="normal_fit")
    )
    with pytest.raises(ValidationFailedError, match=r"norm 0\.5000; axes must be unit vectors"):
        compile_program(
            LiftedSkill.model_validate(LIFTED), ParameterAssignment(values=VALUES), grounding
        )


@pytest.mark.parametrize(
    ("values", "match"),
    [
        (
            {**VALUES, "hover": {"value": 1, "unit": "m"}},
            r"step 1 'approach_ball' \[1:PosAlign\]: target \(0\.500, 0\.100, 1\.030\) m is "
            r"outside the workspace: z 1\.030 > 0\.800 m",
        ),
        (
            {**VALUES, "press": {"value": 45, "unit": "N"}},
            r"step 3 'wipe' \[1:ForceConstant\]: force 45\.0 N exceeds max_force_n 30\.0 N",
        ),
        (
            {**VALUES, "speed": {"value": 1, "unit": "m/s"}},
            r"step 1 'approach_ball': speed 1\.000 m/s exceeds max_speed_mps 0\.500",
        ),
        (
            {**VALUES, "radius": {"value": 0.5, "unit": "m"}},
            r"\[2:PosDMPSpiral\]: target .* is outside the workspace",
        ),
        ({**VALUES, "grasp_time": {"value": 0, "unit": "s"}}, r"duration must be > 0 s"),
    ],
)
def test_unsafe_programs_name_the_controller_the_value_and_the_limit(values, match):
    with pytest.raises(ValidationFailedError, match=match):
        compile_with(values=values)


def test_safety_violations_are_their_own_error_type():
    with pytest.raises(SafetyViolationError):
        compile_with(values={**VALUES, "press": {"value": 45, "unit": "N"}})


def test_a_trajectory_too_fast_for_its_duration_names_the_duration_it_needs():
    lifted = edited(["steps", 2, "duration"], 0.5)
    with pytest.raises(SafetyViolationError, match=r"PosDMPSpiral.*give a duration ≥ \d+\.\d s"):
        compile_with(lifted=lifted)


@pytest.mark.parametrize(
    ("controller", "match"),
    [
        (
            {"type": "AxisAlign", "control": "eef_z", "reference": "-world_z", "angle": 0.3},
            "angle must be 0",
        ),
        (
            {
                "type": "AxisAlign",
                "control": "world_x",
                "reference": "-world_z",
                "about": "world_z",
            },
            "control axis world_x is fixed in the world",
        ),
        (
            {
                "type": "PosAlign",
                "control": "eef_tcp",
                "reference": "ball_body_center",
                "axis": "along(ball_body_center,ball_body_center)",
            },
            "degenerate",
        ),
        (
            {
                "type": "PosDMPSpiral",
                "center": "ball_body_center",
                "axis": "world_z",
                "radius": -0.02,
            },
            "radius must be > 0 m",
        ),
    ],
)
def test_inconsistent_controllers_are_rejected(controller, match):
    lifted = edited(["steps", 0, "controllers", 3], controller)
    with pytest.raises(ValidationFailedError, match=match):
        compile_with(lifted=lifted)


def test_the_program_bytes_do_not_depend_on_the_process_hash_seed():
    script = (
        "import hashlib, sys; sys.path.insert(0, '.');"
        "from common.contracts import codec;"
        "from tests.services.compiler.test_compile import compile_with;"
        "print(hashlib.sha256(codec.encode(compile_with())[0]).hexdigest())"
    )
    digests = {
        subprocess.run(
            [sys.executable, "-c", script],
            cwd=REPO_ROOT,
            env={**os.environ, "PYTHONHASHSEED": seed},
            capture_output=True,
            text=True,
            check=True,
            timeout=60,
        ).stdout.strip()
        for seed in ("1", "2")
    }
    here = hashlib.sha256(codec.encode(compile_with())[0]).hexdigest()
    assert digests == {here}


@pytest.mark.parametrize(("turns", "allowed"), [(0.5, True), (2.25, False)])
def test_one_step_turns_the_wrist_at_most_the_envelope_s_turn(turns, allowed):
    lifted = copy.deepcopy(LIFTED)
    lifted["steps"].append(
        {
            "subtask": "turn",
            "controllers": [
                {
                    "type": "AxisWaypoint",
                    "control": "eef_x",
                    "reference": "eef_x",
                    "about": "world_z",
                    "angles": "$turn",
                },
                {"type": "AxisAlign", "control": "eef_z", "reference": "-world_z"},
            ],
            "duration": 6.0,
        }
    )
    lifted["parameters"].append({"name": "turn", "quantity": "angle", "shape": "scalar_list"})
    values = {**VALUES, "turn": {"value": [turns * 2 * math.pi], "unit": "rad"}}
    if allowed:
        assert compile_with(lifted=lifted, values=values).steps[-1].name == "turn"
        return
    with pytest.raises(SafetyViolationError, match=r"turning 14\.14 rad in one step") as caught:
        compile_with(lifted=lifted, values=values)
    assert "max_step_turn_rad 3.20" in caught.value.message and "strokes" in caught.value.message
    assert caught.value.cause == "parameters"
