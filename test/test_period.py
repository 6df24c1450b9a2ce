"""The tool-speed cap of one period (`runtime/period.py`), on the command it is given."""

from baxter_constrained_ctrl.controllers.base import Command, Status
from baxter_constrained_ctrl.controllers.limits import JointLimits
from baxter_constrained_ctrl.runtime.period import cap_tool_speed
import numpy as np

LIMITS = JointLimits(-np.full(3, 3.0), np.full(3, 3.0), np.full(3, 2.0))
J_START = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.5]])
"""The tool's Jacobian where the period begins [m/rad]; ``1.1 J_START`` where it ends."""


def capped(theta_dot, cap=0.05):
    command = Command(np.array(theta_dot, float), Status.SOLVED)
    return cap_tool_speed(command, (J_START, 1.1 * J_START), np.zeros(3), cap, LIMITS,
                          0.01, None)


def test_the_tool_keeps_to_the_cap_where_the_period_ends_as_where_it_begins():
    command = capped([0.04, 0.03, 0.0])             # 0.05 m/s at the start, 0.055 at the end
    speeds = [np.linalg.norm(J @ command.theta_dot) for J in (J_START, 1.1 * J_START)]
    assert abs(max(speeds) - 0.05) < 1e-12 and speeds[0] < 0.05
    # one factor on every joint: the direction is kept
    np.testing.assert_allclose(command.theta_dot / np.linalg.norm(command.theta_dot),
                               np.array([0.8, 0.6, 0.0]), atol=1e-12)
    assert 'capped' in command.detail


def test_a_command_within_the_cap_all_through_the_period_is_left_alone():
    command = capped([0.02, 0.0, 0.02])
    np.testing.assert_array_equal(command.theta_dot, [0.02, 0.0, 0.02])
    assert command.detail == ''
