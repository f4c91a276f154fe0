"""The agents' reach check against the arm's own inverse kinematics (real pinocchio)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from common.contracts.errors import RobotError
from services.agents.heuristic.reach import reachable_from_above
from services.sim_robot.robot_model import HOME_TCP_ROTATION, RobotModel


@pytest.mark.parametrize(
    "tcp",
    [(0.45, 0.0, 0.1), (0.75, 0.0, 0.1), (0.7, 0.4, 0.1), (0.82, -0.43, 0.11), (1.0, 0.0, 0.1)],
)
def test_reachable_from_above_agrees_with_the_arms_inverse_kinematics(tcp):
    """Where the check says yes, IK finds a pose pointing down with the elbow bent; where IK
    fails, the check says no."""
    model = RobotModel()
    target = pin.SE3(HOME_TCP_ROTATION, np.array(tcp))
    try:
        q = model.inverse_kinematics(target, model.home_configuration())
    except RobotError:
        q = None
    if reachable_from_above(np.array(tcp)):
        assert q is not None and abs(np.sin(q[2])) > 0.3  # the elbow well away from straight
    else:
        assert q is None or abs(np.sin(q[2])) < 0.75
