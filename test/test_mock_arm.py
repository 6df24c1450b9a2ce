"""The mock arm's fixed-step integration, run on events rather than on a timer."""

from baxter_constrained_ctrl.model.kinematics import ArmModel
from baxter_constrained_ctrl.runtime.mock_arm import MockArm
from helpers import THETA0
import numpy as np
import pytest

STEP = 1e-3


def test_advance_integrates_whole_steps_as_a_timer_would():
    arm = MockArm(ArmModel(), THETA0.copy())
    arm.advance(10.0, STEP)                            # starts the clock
    arm.command(np.full(7, 0.1), 10.0)
    arm.advance(10.0105, STEP)                         # 10 whole steps, 0.5 left over
    np.testing.assert_allclose(arm.q, THETA0 + 0.1 * 0.010, atol=1e-12)
    assert arm.clock_s == pytest.approx(10.010)
    arm.advance(10.0112, STEP)                         # the leftover and one more step
    np.testing.assert_allclose(arm.q, THETA0 + 0.1 * 0.011, atol=1e-12)


def test_periods_of_whole_steps_advance_by_whole_steps_each():
    # the clock adds 1 ms steps in floating point; a 10 ms period must still be 10 steps
    # (truncated, one of them came out as 9 and a later one as 11: a 10 % speed spike in
    # the positions a 100 Hz controller saw)
    arm = MockArm(ArmModel(), THETA0.copy())
    arm.advance(0.0, STEP)
    for k in range(1, 301):
        arm.command(np.full(7, 0.1), (k - 1) * 0.01)
        arm.advance(k * 0.01, STEP)
        assert arm.clock_s == pytest.approx(k * 0.01, abs=1e-9), k
    np.testing.assert_allclose(arm.q, THETA0 + 0.1 * 3.0, atol=1e-9)


def test_the_arm_stops_once_no_command_came_for_the_timeout():
    arm = MockArm(ArmModel(), THETA0.copy(), command_timeout_s=0.2)
    arm.advance(0.0, STEP)
    arm.command(np.full(7, 0.1), 0.0)
    arm.advance(1.0, STEP)                             # one call, 1000 steps
    moved = arm.q - THETA0
    np.testing.assert_allclose(moved, 0.1 * 0.2, atol=0.1 * 2 * STEP)
    np.testing.assert_array_equal(arm.velocity, 0.0)
    assert arm.timeouts == 1
