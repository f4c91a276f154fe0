"""The arm in the 3D view: its model posed from the joint states the robot reports."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.base import Pose
from common.contracts.errors import ConfigError
from common.contracts.robot import GripperCommand, ResetRequest, RobotState, StepRequest
from services.sim_robot.sim import SimRobot, home_command
from services.viz import entities as ent
from services.viz.arm import SIMULATED_ARM, ArmModel
from services.viz.recording import write_recording
from tests.services.viz.builders import full_run
from tests.services.viz.readback import p, read
from tests.support import samples as sample_records


@pytest.fixture(scope="module")
def arm() -> ArmModel:
    return ArmModel(SIMULATED_ARM)


@pytest.fixture(scope="module")
def states() -> list[RobotState]:
    """The real simulated arm at home with the gripper open, then moved 10 cm out and
    down with the gripper closed."""
    with SimRobot() as robot:
        first = robot.reset(ResetRequest(scene="ball_basket", seed=3)).robot_state
        target = np.add(first.tcp_pose.position, (0.1, 0.05, -0.1))
        command = home_command(GripperCommand(action="close"))
        moved_pose = Pose(position=tuple(target), quaternion=first.tcp_pose.quaternion)
        command = command.model_copy(update={"tcp_target": moved_pose})
        for _ in range(20):
            moved = robot.step(StepRequest(command=command, duration_s=0.1))
    return [first, moved]


def _q(arm: ArmModel, state: RobotState) -> np.ndarray:
    trajectory = sample_records.trajectory(1).model_copy(
        update={
            "joint_positions": np.array([state.joint_positions]),
            "gripper_width_m": np.array([state.gripper_width_m]),
        }
    )
    q = arm.configurations(trajectory)
    assert q is not None
    return q[0]


def test_the_model_puts_the_tcp_where_the_robot_reports_it(arm, states):
    first, moved = states
    assert np.linalg.norm(np.subtract(moved.tcp_pose.position, first.tcp_pose.position)) > 0.1
    for state in states:
        np.testing.assert_allclose(
            arm.frame_position("tcp", _q(arm, state)), state.tcp_pose.position, atol=1e-3
        )


def test_the_fingers_open_as_far_as_the_reported_jaw(arm, states):
    gaps = []
    for state in states:
        placements = arm.placements(_q(arm, state)[None, :])
        left = placements[f"{ent.ARM}/finger_left_pad"][0][0]
        right = placements[f"{ent.ARM}/finger_right_pad"][0][0]
        gaps.append(float(np.linalg.norm(left - right)))
        # the pads close symmetrically about the TCP's approach line
        tcp = np.asarray(state.tcp_pose.position)
        approach = state.tcp_pose.matrix()[:3, 2]
        middle = (left + right) / 2 - tcp
        assert np.linalg.norm(middle - (middle @ approach) * approach) < 1e-3
    opened, closed = gaps
    assert states[0].gripper_width_m - states[1].gripper_width_m > 0.02
    assert opened - closed == pytest.approx(
        states[0].gripper_width_m - states[1].gripper_width_m, abs=1e-3
    )


def test_a_recording_shows_the_arm_moving_with_the_joint_states(arm, tmp_path):
    run = full_run(30)
    back = read(write_recording(run.record(), tmp_path))
    pieces = sorted(e for e in back.entities if e.startswith(p(ent.ARM) + "/"))
    assert len(pieces) == len(arm.pieces) >= 10
    wrist = p(f"{ent.ARM}/wrist_3_geom")
    assert back.rows(wrist, static=False) == 2 * 30 + 2  # poses of both executions, a shape each
    translations = [
        row[0] for row in back.values(wrist, "Transform3D:translation") if row is not None
    ]
    joints = sample_records.trajectory(30)
    expected = arm.placements(arm.configurations(joints))[f"{ent.ARM}/wrist_3_geom"][0]
    np.testing.assert_allclose(translations[:30], expected, atol=1e-6)
    assert np.ptp(np.asarray(translations[:30]), axis=0).max() > 0.01  # the shoulder turned
    assert back.values(p(f"{ent.ARM}/palm_geom"), "Boxes3D:half_sizes")


def test_a_missing_robot_description_is_named():
    with pytest.raises(ConfigError, match=r"no_such_arm\.urdf"):
        ArmModel(SIMULATED_ARM.with_name("no_such_arm.urdf"))
