"""One description, two consumers: pinocchio and MuJoCo agree on kinematics and gravity."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin

from services.sim_robot.robot_model import (
    ARM_JOINTS,
    HOME_TCP_POSITION_M,
    HOME_TCP_ROTATION,
    ROBOT_XML,
    TCP_SITE,
    RobotModel,
)


def test_pinocchio_and_mujoco_agree_on_tcp_pose_and_gravity():
    robot = RobotModel()
    model = mujoco.MjModel.from_xml_path(str(ROBOT_XML))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 6)
        data.qpos[:] = 0.0
        data.qpos[[model.joint(n).qposadr[0] for n in ARM_JOINTS]] = q
        data.qpos[-2:] = 0.02125  # the fingers where pinocchio locked them
        mujoco.mj_forward(model, data)
        tcp = robot.tcp_pose(q)
        np.testing.assert_allclose(tcp.translation, data.site(TCP_SITE).xpos, atol=1e-12)
        np.testing.assert_allclose(tcp.rotation, data.site(TCP_SITE).xmat.reshape(3, 3), atol=1e-12)
        gravity = pin.computeGeneralizedGravity(robot.model, robot.data, q)
        np.testing.assert_allclose(gravity, data.qfrc_bias[:6], atol=1e-9)


def test_ur5e_joint_limits_and_tool_mass_come_from_the_description():
    robot = RobotModel()
    np.testing.assert_allclose(robot.upper_limits, [2 * np.pi] * 2 + [np.pi] + [2 * np.pi] * 3)
    model = mujoco.MjModel.from_xml_path(str(ROBOT_XML))
    assert robot.tool_mass_kg == np.float64(model.body_subtreemass[model.body("gripper").id])


def test_home_pose_points_the_gripper_down_at_the_documented_position():
    robot = RobotModel()
    tcp = robot.tcp_pose(robot.home_configuration())
    np.testing.assert_allclose(tcp.translation, HOME_TCP_POSITION_M, atol=1e-9)
    np.testing.assert_allclose(tcp.rotation, HOME_TCP_ROTATION, atol=1e-9)
    assert tcp.rotation[:, 2] @ np.array([0, 0, -1.0]) > 0.999  # approach points down
