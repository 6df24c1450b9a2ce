"""
Desired tool trajectories ``p_d(t)``, ``p_d'(t)`` in the base frame (FORMULATION.md section 4).

Every trajectory is relative to the tool position ``p0`` at the start of tracking and
implements the `Trajectory` contract: ``sample(t) -> (p_d [m], p_d_dot [m/s])``, both
shape (3,), with time ``t`` [s] since the start; after ``duration_s`` it holds the end.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, replace
import math
from typing import NamedTuple, Protocol

import numpy as np
import numpy.typing as npt
from scipy.interpolate import CubicSpline

from .errors import InvalidParameter, shown


class Sample(NamedTuple):
    """Desired position [m] and velocity [m/s] of the tool in ``B``."""

    position_m: np.ndarray
    velocity_m_s: np.ndarray


class Trajectory(Protocol):
    """What every trajectory offers."""

    duration_s: float

    def sample(self, t: float) -> Sample:
        """Return ``p_d(t), p_d'(t)``."""

    def moved_to(self, p0: npt.ArrayLike) -> 'Trajectory':
        """Return the same path relative to the tool position ``p0`` [m]."""


@dataclass(frozen=True)
class Figure8:
    r"""
    The paper's figure-8 (eq. 22), relative to ``p0``.

    .. math:: p_d(t) = p_0 + [a_x \sin \omega t,\; a_y (\cos 2\omega t - 1),\;
              a_z \sin 2\omega t],\quad \omega = 2\pi / \text{period}
    """

    p0: np.ndarray
    amplitude_m: tuple[float, float, float] = (0.015, 0.066, 0.030)
    period_s: float = 40.0
    duration_s: float = 40.0

    def sample(self, t: float) -> Sample:
        """Return ``p_d(t), p_d'(t)``; clamped to the end after ``duration_s``."""
        t = min(max(t, 0.0), self.duration_s)
        ax, ay, az = self.amplitude_m
        w = 2.0 * math.pi / self.period_s
        s1, c1, s2, c2 = math.sin(w * t), math.cos(w * t), math.sin(2 * w * t), math.cos(2 * w * t)
        offset = np.array([ax * s1, ay * (c2 - 1.0), az * s2])
        velocity = np.array([ax * w * c1, -2.0 * ay * w * s2, 2.0 * az * w * c2])
        if t >= self.duration_s:
            velocity = np.zeros(3)
        return Sample(self.p0 + offset, velocity)

    def moved_to(self, p0: npt.ArrayLike) -> 'Figure8':
        """Return the same figure-8 relative to ``p0`` [m]."""
        return replace(self, p0=np.array(p0, dtype=float))


@dataclass(frozen=True)
class Hold:
    """Hold the start position ``p0`` for ``duration_s``."""

    p0: np.ndarray
    duration_s: float = 40.0

    def sample(self, t: float) -> Sample:
        """Return ``p0`` and zero velocity."""
        return Sample(self.p0.copy(), np.zeros(3))

    def moved_to(self, p0: npt.ArrayLike) -> 'Hold':
        """Return the hold of ``p0`` [m] for as long."""
        return replace(self, p0=np.array(p0, dtype=float))


class Waypoints:
    """
    Timed waypoints ``(t_i, offset_i)`` relative to ``p0``, linear or cubic in time.

    The first waypoint must be at t = 0 with offset (0, 0, 0) so tracking starts where
    the tool is. Cubic interpolation is a clamped spline (zero velocity at both ends).
    A file of them is read by `params.read_waypoints`.
    """

    duration_s: float

    def __init__(self, p0: npt.ArrayLike, times_s: npt.ArrayLike, offsets_m: npt.ArrayLike,
                 interpolation: str = 'linear') -> None:
        times = np.asarray(times_s, dtype=float)
        offsets = np.asarray(offsets_m, dtype=float)
        if times.ndim != 1 or times.size < 2 or offsets.shape != (times.size, 3):
            raise InvalidParameter(
                f'waypoints need at least 2 rows of (t, x, y, z); got times {times.shape} '
                f'and offsets {offsets.shape}')
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(offsets))):
            raise InvalidParameter('waypoints contain a non-finite value')
        if times[0] != 0.0 or np.any(offsets[0] != 0.0):
            raise InvalidParameter(
                f'the first waypoint must be t = 0 at offset (0, 0, 0), got t = {times[0]} '
                f'offset {offsets[0].tolist()}')
        if np.any(np.diff(times) <= 0):
            raise InvalidParameter('waypoint times must be strictly increasing')
        if interpolation not in ('linear', 'cubic'):
            raise InvalidParameter(
                f"waypoints_interpolation must be 'linear' or 'cubic', got {shown(interpolation)}")
        self.p0 = np.asarray(p0, dtype=float)
        self.times_s, self.offsets_m = times, offsets
        self.duration_s = float(times[-1])
        self.interpolation = interpolation
        self._spline = (CubicSpline(times, offsets, bc_type='clamped')
                        if interpolation == 'cubic' else None)

    def moved_to(self, p0: npt.ArrayLike) -> 'Waypoints':
        """Return the same path relative to ``p0`` [m] (rows and spline shared, not rebuilt)."""
        moved = copy.copy(self)
        moved.p0 = np.asarray(p0, dtype=float)
        return moved

    def sample(self, t: float) -> Sample:
        """Return ``p_d(t), p_d'(t)``, holding the last waypoint after the end."""
        if t >= self.duration_s:
            return Sample(self.p0 + self.offsets_m[-1], np.zeros(3))
        t = max(t, 0.0)
        if self._spline is not None:
            return Sample(self.p0 + self._spline(t), self._spline(t, 1))
        i = int(np.searchsorted(self.times_s, t, side='right')) - 1
        t0, t1 = self.times_s[i], self.times_s[i + 1]
        slope = (self.offsets_m[i + 1] - self.offsets_m[i]) / (t1 - t0)
        return Sample(self.p0 + self.offsets_m[i] + slope * (t - t0), slope)
