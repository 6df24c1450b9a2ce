r"""
Streamed targets and velocities through a jerk-limited filter (Ruckig).

A new streamed input starts a new piece from the desired point's position, velocity and
acceleration at that instant: Ruckig's time-optimal profile to the target position (at
rest) or to the target velocity, within per-axis limits

.. math:: v_i^{max} = v_{max} u_i,\quad a_i^{max} = a_{max} u_i,\quad
          j_i^{max} = j_{max} u_i,\quad
          u = \frac{\max(|d|, \epsilon\|d\|_\infty)}{\|\max(|d|, \epsilon\|d\|_\infty)\|_2}

with ``d`` the displacement (position input) or velocity change (velocity input): the
limits are shares of the norms along the motion's direction, so that in 2-norm the tool
is never faster than ``v_max`` [m/s] (a velocity input is first clipped to it). After the
profile a position piece holds the target; a velocity piece keeps its velocity (the
caller ends it with a piece to zero velocity when the stream stops).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from ruckig import (ControlInterface, InputParameter, Result, Ruckig, Synchronization,
                    Trajectory as Profile)

from ..errors import BaxterCtrlError
from ..trajectory import Sample

FLOOR = 0.05
"""Smallest share of a limit an axis gets (``epsilon``), so no axis is frozen."""


class ServoLimits(NamedTuple):
    """The filter's limits on the tool's motion in 2-norm."""

    speed_m_s: float
    acceleration_m_s2: float
    jerk_m_s3: float


class ServoPiece:
    """One Ruckig profile, sampled in its own time [s] from when it began."""

    def __init__(self, profile: Profile) -> None:
        self._profile = profile
        self.duration_s = float(profile.duration)

    def sample(self, t: float) -> Sample:
        """Return ``p_d(t), p_d'(t)`` (clamped to 0 before the piece began)."""
        position, velocity, _ = self._profile.at_time(max(t, 0.0))
        return Sample(np.array(position), np.array(velocity))

    def moved_to(self, p0) -> 'ServoPiece':
        """Return the piece itself (absolute positions)."""
        return self


def _shares(direction: np.ndarray) -> np.ndarray:
    """Return ``u`` of the module doc for ``direction`` (equal shares if it is zero)."""
    size = np.abs(direction)
    top = size.max()
    if top <= 0.0:
        return np.full(3, 1.0 / np.sqrt(3.0))
    size = np.maximum(size / top, FLOOR)      # scaled first: no underflow of a tiny one
    return size / np.linalg.norm(size)


def _profile(start: Sample, acceleration: np.ndarray, limits: ServoLimits,
             direction: np.ndarray, **targets) -> ServoPiece:
    """Return Ruckig's profile from ``start`` to ``targets`` within ``limits``."""
    u = _shares(direction)
    problem = InputParameter(3)
    problem.current_position = start.position_m.tolist()
    problem.current_velocity = start.velocity_m_s.tolist()
    problem.current_acceleration = np.asarray(acceleration, dtype=float).tolist()
    problem.max_velocity = (limits.speed_m_s * u).tolist()
    problem.max_acceleration = (limits.acceleration_m_s2 * u).tolist()
    problem.max_jerk = (limits.jerk_m_s3 * u).tolist()
    problem.synchronization = Synchronization.Phase     # a straight line where it can
    for name, value in targets.items():
        setattr(problem, name, np.asarray(value, dtype=float).tolist())
    if 'target_position' not in targets:
        problem.control_interface = ControlInterface.Velocity
    profile = Profile(3)
    result = Ruckig(3).calculate(problem, profile)
    if result not in (Result.Working, Result.Finished):
        raise BaxterCtrlError(f'no servo profile from {start} ({result.name})')
    return ServoPiece(profile)


def servo_to_position(start: Sample, acceleration: np.ndarray, target_m: np.ndarray,
                      limits: ServoLimits) -> ServoPiece:
    """Return the piece from ``start`` to rest at ``target_m`` [m]."""
    target = np.asarray(target_m, dtype=float)
    return _profile(start, acceleration, limits, target - start.position_m,
                    target_position=target, target_velocity=np.zeros(3),
                    target_acceleration=np.zeros(3))


def servo_to_velocity(start: Sample, acceleration: np.ndarray, velocity_m_s: np.ndarray,
                      limits: ServoLimits) -> ServoPiece:
    """Return the piece from ``start`` to the tool velocity ``velocity_m_s`` (clipped) [m/s]."""
    velocity = np.asarray(velocity_m_s, dtype=float)
    speed = float(np.linalg.norm(velocity))
    if speed > limits.speed_m_s:
        velocity = velocity * (limits.speed_m_s / speed)
    return _profile(start, acceleration, limits, velocity - start.velocity_m_s,
                    target_velocity=velocity, target_acceleration=np.zeros(3))


__all__ = ['ServoLimits', 'ServoPiece', 'servo_to_position', 'servo_to_velocity']
