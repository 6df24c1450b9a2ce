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

from dataclasses import dataclass, replace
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
    Angle limits ``lower``, ``upper`` [rad], speed limits ``speed`` [rad/s], shape (n,).

    ``acceleration`` [rad/s^2] (None: none) bounds how much a command may change from the
    one before in a period: ``|theta_dot - theta_dot_prev| <= a T`` per joint. Copies,
    checked at construction (same shape, ``lower < upper``, ``speed > 0``,
    ``acceleration > 0``, all finite); not written to afterwards.
    """

    lower: np.ndarray
    upper: np.ndarray
    speed: np.ndarray
    acceleration: np.ndarray | None = None

    def __post_init__(self) -> None:
        names = ['lower', 'upper', 'speed']
        if self.acceleration is not None:
            names.append('acceleration')
        arrays = {}
        for name in names:
            value = np.array(getattr(self, name), dtype=float)
            if name == 'acceleration' and value.ndim == 0:
                value = np.full(np.shape(self.lower), float(value))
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
        if 'acceleration' in arrays and np.any(arrays['acceleration'] <= 0):
            raise InvalidParameter('acceleration limits must be > 0 (None: none), got '
                                   f'{arrays["acceleration"]}')

    @classmethod
    def of_arm(cls, arm, acceleration_rad_s2: float = 0.0) -> 'JointLimits':
        """Return the limits of an `ArmModel` (paper Table 1); acceleration 0: none."""
        return cls(arm.lower_limits_rad, arm.upper_limits_rad, arm.speed_limits_rad_s,
                   acceleration_rad_s2 if acceleration_rad_s2 > 0.0 else None)

    @property
    def n(self) -> int:
        """Return the number of joints."""
        return self.lower.size

    def within_box(self, box_rad_s: npt.ArrayLike) -> 'JointLimits':
        """Return these limits with every speed limit at most ``box_rad_s`` [rad/s]."""
        return replace(self, speed=np.minimum(self.speed, box_rad_s))

    def inside(self, margin_rad: float) -> 'JointLimits':
        """Return these limits with the angle range narrowed by ``margin_rad`` at each end."""
        return replace(self, lower=self.lower + margin_rad, upper=self.upper - margin_rad)

    def velocity_bounds(self, q: npt.ArrayLike, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        r"""
        Return the joint-velocity box of one period at ``q`` [rad/s] (paper eqs. 19, 20).

        .. math:: \max\big((\theta^- - \theta) / T, -\dot\theta^{max}\big) \le \dot\theta
                  \le \min\big((\theta^+ - \theta) / T, \dot\theta^{max}\big)
        """
        q = np.asarray(q, dtype=float)
        return (np.maximum((self.lower - q) / dt_s, -self.speed),
                np.minimum((self.upper - q) / dt_s, self.speed))

    def change_bounds(self, previous: np.ndarray | None,
                      dt_s: float) -> tuple[np.ndarray, np.ndarray] | None:
        """Return ``previous -+ a T`` [rad/s], or None without an acceleration limit."""
        if self.acceleration is None or previous is None:
            return None
        step = self.acceleration * dt_s
        return previous - step, previous + step

    def scale(self, theta_dot: np.ndarray, q: np.ndarray, dt_s: float) -> Scaled:
        """Return `scale_into_limits` of ``theta_dot`` at ``q`` against these limits."""
        return scale_into_limits(theta_dot, q, dt_s, self.speed, self.lower, self.upper)

    def limit(self, theta_dot: np.ndarray, q: np.ndarray, dt_s: float,
              status: Status = Status.SOLVED, detail: str = '',
              previous: np.ndarray | None = None) -> Command:
        """
        Return ``theta_dot`` scaled into the speed and angle limits at ``q`` (`limit`).

        With ``previous`` (the command before) and an acceleration limit, the command is
        then moved from ``previous`` by at most ``a T`` (`limit_change`) and, if that left
        the speed or angle box at ``q`` (the box moved with the pose), scaled into it
        again: an angle limit wins over the acceleration limit.
        """
        command = limit(theta_dot, q, dt_s, self.speed, self.lower, self.upper, status, detail)
        moved = self.limit_change(command, previous, dt_s)
        if moved is command:
            return command
        return limit(moved.theta_dot, q, dt_s, self.speed, self.lower, self.upper,
                     moved.status, moved.detail)

    def limit_change(self, command: Command, previous: np.ndarray | None,
                     dt_s: float) -> Command:
        r"""
        Return ``command`` moved from ``previous`` by at most ``a T`` per joint.

        .. math:: \dot\theta = \dot\theta_{prev} + f (\dot\theta_c - \dot\theta_{prev}),
                  \quad f = \min\big(1, \min_i a_i T / |\dot\theta_{c,i} -
                  \dot\theta_{prev,i}|\big)

        Both ends are in the speed and angle box (a convex set), so the blend is too; a
        singular halt's zero command is taken at once.
        """
        if self.change_bounds(previous, dt_s) is None or command.status is Status.SINGULAR:
            return command
        change = command.theta_dot - previous
        largest = np.abs(change) / (self.acceleration * dt_s)
        worst = float(largest.max())
        if worst <= 1.0:
            return command
        theta_dot = previous + change / worst
        if worst <= 1.0 + NEGLIGIBLE_SCALING:     # a solver's tolerance: exact, unreported
            return Command(theta_dot, command.status, command.detail)
        note = (f'moved {1.0 / worst:.3g} of the way (acceleration limit '
                f'{float(self.acceleration.min()):g} rad/s^2)')
        status = Status.ACCELERATION_LIMITED if command.status is Status.SOLVED else \
            command.status
        return Command(theta_dot, status,
                       f'{command.detail}; {note}' if command.detail else note)


__all__ = ['JointLimits', 'limit', 'NEGLIGIBLE_SCALING', 'scale_into_limits', 'Scaled']
