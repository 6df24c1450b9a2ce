"""
A kinematic stand-in for Baxter's arm: integrates velocity commands like the robot does.

Commanded right-arm velocities are clamped to the speed limits of FORMULATION.md
section 1 and integrated ``theta <- theta + theta_dot dt``, with the angles clamped to
their limits; as on Baxter, the arm stops when no command has arrived for
``command_timeout_s`` (0.2 s). Every other joint of Baxter is reported and stays put.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from ..errors import InvalidInput
from ..model.kinematics import ArmModel

BAXTER_JOINTS: tuple[str, ...] = (
    'head_nod', 'head_pan',
    'left_e0', 'left_e1', 'left_s0', 'left_s1', 'left_w0', 'left_w1', 'left_w2',
    'l_gripper_l_finger_joint', 'l_gripper_r_finger_joint',
    'right_e0', 'right_e1', 'right_s0', 'right_s1', 'right_w0', 'right_w1', 'right_w2',
    'r_gripper_l_finger_joint', 'r_gripper_r_finger_joint', 'torso_t0')
"""Every joint Baxter publishes on /robot/joint_states, in Baxter's (alphabetical) order."""
STEP_ROUNDING = 1e-6
"""
A step due within this share of a step is due: the clock adds ``step_s`` in floating point,
and ten 1 ms steps fall short of 10 ms by about 1e-15 s, which truncation would count as
nine (the plant then lags its caller by a step, and moves 11 steps in some other period).
"""


def check_within_limits(arm: ArmModel, q: npt.ArrayLike) -> np.ndarray:
    """Return ``q`` [rad] as a (7,) array; raise `InvalidInput` if it is outside the limits."""
    q = arm.check_configuration(q).copy()
    outside = (q < arm.lower_limits_rad) | (q > arm.upper_limits_rad)
    if np.any(outside):
        which = ', '.join(f'{arm.joint_names[i]} = {q[i]:.4g} not in '
                          f'[{arm.lower_limits_rad[i]:.4g}, {arm.upper_limits_rad[i]:.4g}]'
                          for i in np.flatnonzero(outside))
        raise InvalidInput(f'initial joint positions outside the joint limits [rad]: {which}')
    return q


def check_command(arm: ArmModel, theta_dot: npt.ArrayLike) -> np.ndarray:
    """Return a velocity command [rad/s] as (7,) floats; raise `InvalidInput` unless finite."""
    theta_dot = np.asarray(theta_dot, dtype=float)
    if theta_dot.shape != (arm.n,) or not np.all(np.isfinite(theta_dot)):
        raise InvalidInput(f'velocity command must be {arm.n} finite numbers, got '
                           f'{np.ravel(theta_dot).tolist()}')
    return theta_dot


class FixedStepPlant:
    """The clock both plants share: whole fixed steps of ``integrate`` up to a time."""

    clock_s: float | None            # time integrated up to [s] (None before the start)

    def advance(self, now_s: float, step_s: float) -> None:
        """
        Integrate in whole steps of ``step_s`` [s] up to ``now_s`` (the first call starts).

        The same fixed-step integration a timer at ``1 / step_s`` would run, computed
        when a command arrives or a state is published instead of on a timer of its own:
        a command takes effect at the next step boundary, as it would with the timer.
        """
        if self.clock_s is None or now_s < self.clock_s:
            self.clock_s = now_s
            return
        steps = int((now_s - self.clock_s) / step_s + STEP_ROUNDING)
        for _ in range(steps):
            self.clock_s += step_s
            self.integrate(self.clock_s, step_s)

    def integrate(self, now_s: float, dt_s: float) -> None:
        """Advance the plant by one step of ``dt_s`` [s] ending at ``now_s``."""
        raise NotImplementedError


@dataclass
class MockArm(FixedStepPlant):
    """Integrator of right-arm velocity commands with Baxter's limits and timeout."""

    arm: ArmModel
    q: np.ndarray
    command_timeout_s: float = 0.2
    velocity: np.ndarray = field(init=False)
    effort: np.ndarray = field(init=False)   # joint torques [N m], (7,): none in kinematics
    _last_command_s: float = field(default=-np.inf, init=False)
    clamped_speed: int = field(default=0, init=False)
    timeouts: int = field(default=0, init=False)
    angle_clamps: int = field(default=0, init=False)   # integrations stopped at a limit
    clock_s: float | None = field(default=None, init=False)  # time integrated up to

    def __post_init__(self) -> None:
        self.q = check_within_limits(self.arm, self.q)
        self.velocity = np.zeros(self.arm.n)
        self.effort = np.zeros(self.arm.n)

    def command(self, theta_dot: npt.ArrayLike, now_s: float) -> None:
        """Take a velocity command [rad/s] (arm joint order); non-finite ones are refused."""
        theta_dot = check_command(self.arm, theta_dot)
        limit = self.arm.speed_limits_rad_s
        if np.any(np.abs(theta_dot) > limit):
            self.clamped_speed += 1
        self.velocity = np.clip(theta_dot, -limit, limit)
        self._last_command_s = now_s

    def integrate(self, now_s: float, dt_s: float) -> None:
        """Advance by ``dt_s`` [s]; stop the arm if the last command is too old."""
        if now_s - self._last_command_s > self.command_timeout_s:
            if np.any(self.velocity != 0.0):
                self.timeouts += 1
            self.velocity = np.zeros(self.arm.n)
        q = self.q + self.velocity * dt_s
        at_limit = (q < self.arm.lower_limits_rad) | (q > self.arm.upper_limits_rad)
        self.angle_clamps += int(np.any(at_limit))
        self.q = np.clip(q, self.arm.lower_limits_rad, self.arm.upper_limits_rad)
        self.velocity = np.where(at_limit, 0.0, self.velocity)
