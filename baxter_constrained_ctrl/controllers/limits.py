"""
Uniform scaling of a joint-velocity command into speed and angle limits.

Scaling the whole vector by one factor ``f`` in [0, 1] keeps its direction and keeps the
chain constraint exactly (``H J_C (f theta_dot) = f H J_C theta_dot``), which clipping
joints one by one would not.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Scaled(NamedTuple):
    """The scaled command, the factor used, and which limit set it ('', 'speed', 'angle')."""

    theta_dot: np.ndarray
    factor: float
    limited_by: str


def scale_into_limits(theta_dot: np.ndarray, q: np.ndarray, dt_s: float,
                      speed_limit: np.ndarray, lower: np.ndarray,
                      upper: np.ndarray) -> Scaled:
    r"""
    Return ``f theta_dot`` with the largest ``f`` in [0, 1] that keeps every joint in limits.

    The limits, for every joint i:

    .. math:: |f \dot\theta_i| \le \dot\theta^{max}_i,\quad
              \theta^-_i \le \theta_i + f \dot\theta_i T \le \theta^+_i

    A joint already outside its angle range may only move back towards it; if the command
    moves it further out, ``f = 0`` (halt). Non-finite commands give ``f = 0``.
    """
    reached = q + theta_dot * dt_s
    if (np.abs(theta_dot) <= speed_limit).all() and (reached >= lower).all() \
            and (reached <= upper).all():
        return Scaled(theta_dot, 1.0, '')        # the common case, decided in four ops
    if not np.all(np.isfinite(theta_dot)):
        return Scaled(np.zeros_like(theta_dot), 0.0, 'non-finite')
    speed = np.abs(theta_dot)
    over = speed > speed_limit
    f_speed = float((speed_limit[over] / speed[over]).min()) if over.any() else 1.0
    step = theta_dot * dt_s
    moving = step != 0.0
    room = np.where(step > 0, upper - q, lower - q)[moving]      # signed room left
    f_angle = float(max((room / step[moving]).min(), 0.0)) if moving.any() else 1.0
    factor = min(f_speed, f_angle, 1.0)
    if factor >= 1.0:
        return Scaled(theta_dot, 1.0, '')
    limited_by = 'speed' if f_speed <= f_angle else 'angle'
    return Scaled(theta_dot * factor, factor, limited_by)
