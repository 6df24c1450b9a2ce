"""
The joints' limits as one value, and the uniform scaling of a command into them.

`JointLimits` holds the angle and speed limits every controller obeys (as pink and mink
give each limit a class); its `JointLimits.limit` is what every controller calls (scale,
and say so in the command's status), `scale_into_limits` the factor and which limit set
it; the arithmetic is the compiled `limit_factor`.

Scaling the whole vector by one factor ``f`` in [0, 1] keeps its direction and keeps the
chain constraint exactly (``H J_C (f theta_dot) = f H J_C theta_dot``), which clipping
joints one by one would not.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from .base import Command, Status
from ..errors import InvalidParameter
from ..model._kernels import limit_factor, LIMITED_BY

NON_FINITE = LIMITED_BY.index('non-finite')
NEGLIGIBLE_SCALING = 1e-5
"""Scaling by a factor closer to 1 than this is applied but not reported."""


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
    moves it further out, ``f = 0`` (halt). Non-finite commands give ``f = 0``. The
    arithmetic is `limit_factor`'s (compiled: a few microseconds instead of ~20).
    """
    factor, code = limit_factor(theta_dot, q, dt_s, speed_limit, lower, upper)
    if code == 0:
        return Scaled(theta_dot, 1.0, '')
    if code == NON_FINITE:
        return Scaled(np.zeros_like(theta_dot), 0.0, LIMITED_BY[code])
    return Scaled(theta_dot * factor, factor, LIMITED_BY[code])


def limit(theta_dot: np.ndarray, q: np.ndarray, dt_s: float, speed_limit: np.ndarray,
          lower: np.ndarray, upper: np.ndarray, status: Status = Status.SOLVED,
          detail: str = '') -> Command:
    """Scale ``theta_dot`` into the limits and say so in the status."""
    scaled = scale_into_limits(theta_dot, q, dt_s, speed_limit, lower, upper)
    if scaled.factor >= 1.0 - NEGLIGIBLE_SCALING:
        # A solver meets bounds to its tolerance: such a factor is not worth reporting.
        return Command(scaled.theta_dot, status, detail)
    note = f'scaled by {scaled.factor:.3g} ({scaled.limited_by} limit)'
    if status is Status.SOLVED:
        status = Status.SPEED_SCALED if scaled.limited_by == 'speed' else Status.LIMIT_SCALED
    return Command(scaled.theta_dot, status, f'{detail}; {note}' if detail else note)


@dataclass(frozen=True)
class JointLimits:
    """
    Angle limits ``lower``, ``upper`` [rad] and speed limits ``speed`` [rad/s], shape (n,).

    Copies, checked at construction (same shape, ``lower < upper``, ``speed > 0``, all
    finite); not written to afterwards.
    """

    lower: np.ndarray
    upper: np.ndarray
    speed: np.ndarray

    def __post_init__(self) -> None:
        arrays = {}
        for name in ('lower', 'upper', 'speed'):
            value = np.array(getattr(self, name), dtype=float)
            arrays[name] = value
            object.__setattr__(self, name, value)
        shapes = {name: a.shape for name, a in arrays.items()}
        if len(set(shapes.values())) != 1 or arrays['lower'].ndim != 1:
            raise InvalidParameter(f'joint limits must be vectors of one length, got {shapes}')
        if not all(np.all(np.isfinite(a)) for a in arrays.values()):
            raise InvalidParameter('joint limits must be finite')
        if np.any(arrays['lower'] >= arrays['upper']):
            raise InvalidParameter(f'joint limits need lower < upper, got {arrays["lower"]} '
                                   f'and {arrays["upper"]}')
        if np.any(arrays['speed'] <= 0):
            raise InvalidParameter(f'speed limits must be > 0, got {arrays["speed"]}')

    @classmethod
    def of_arm(cls, arm) -> 'JointLimits':
        """Return the limits of an `ArmModel` (paper Table 1)."""
        return cls(arm.lower_limits_rad, arm.upper_limits_rad, arm.speed_limits_rad_s)

    @property
    def n(self) -> int:
        """Return the number of joints."""
        return self.lower.size

    def within_box(self, box_rad_s: npt.ArrayLike) -> 'JointLimits':
        """Return these limits with every speed limit at most ``box_rad_s`` [rad/s]."""
        return JointLimits(self.lower, self.upper, np.minimum(self.speed, box_rad_s))

    def inside(self, margin_rad: float) -> 'JointLimits':
        """Return these limits with the angle range narrowed by ``margin_rad`` at each end."""
        return JointLimits(self.lower + margin_rad, self.upper - margin_rad, self.speed)

    def velocity_bounds(self, q: npt.ArrayLike, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        r"""
        Return the joint-velocity box of one period at ``q`` [rad/s] (paper eqs. 19, 20).

        .. math:: \max\big((\theta^- - \theta) / T, -\dot\theta^{max}\big) \le \dot\theta
                  \le \min\big((\theta^+ - \theta) / T, \dot\theta^{max}\big)
        """
        q = np.asarray(q, dtype=float)
        return (np.maximum((self.lower - q) / dt_s, -self.speed),
                np.minimum((self.upper - q) / dt_s, self.speed))

    def scale(self, theta_dot: np.ndarray, q: np.ndarray, dt_s: float) -> Scaled:
        """Return `scale_into_limits` of ``theta_dot`` at ``q`` against these limits."""
        return scale_into_limits(theta_dot, q, dt_s, self.speed, self.lower, self.upper)

    def limit(self, theta_dot: np.ndarray, q: np.ndarray, dt_s: float,
              status: Status = Status.SOLVED, detail: str = '') -> Command:
        """Return `limit` of ``theta_dot`` at ``q`` against these limits."""
        return limit(theta_dot, q, dt_s, self.speed, self.lower, self.upper, status, detail)


__all__ = ['JointLimits', 'limit', 'NEGLIGIBLE_SCALING', 'scale_into_limits', 'Scaled']
