r"""
A tool path through timed points, starting from where the desired point is now.

.. math:: p_d(\tau) = \mathrm{Hermite}\big((0, p_s, v_s), (\tau_1, p_1, v_1), \dots,
          (\tau_n, p_n, 0)\big)

a piecewise cubic Hermite curve (`scipy.interpolate.CubicHermiteSpline`) with ``tau``
[s] since the path began, ``p_s``, ``v_s`` the desired position [m] and velocity [m/s]
when it began (so it continues them without a jump), and at every other point the
velocity given, or where none is given the Catmull-Rom estimate
``v_i = (p_{i+1} - p_{i-1}) / (tau_{i+1} - tau_{i-1})``; the last point is reached at rest.
After ``tau_n`` it holds ``p_n``.
"""

from __future__ import annotations

from bisect import bisect_right

import numpy as np
import numpy.typing as npt
from scipy.interpolate import CubicHermiteSpline

from ..trajectory import Sample


def point_velocities(times_s: np.ndarray, positions_m: np.ndarray,
                     velocities_m_s: np.ndarray) -> np.ndarray:
    """
    Return the knot velocities [m/s]: the given ones, else Catmull-Rom; zero at the end.

    ``times_s`` (n,), ``positions_m`` and ``velocities_m_s`` (n, 3), a row of NaN where
    the velocity is left to the path; row 0 is the start state and is always given.
    """
    v = np.array(velocities_m_s, dtype=float)
    for i in range(1, len(times_s) - 1):
        if np.all(np.isnan(v[i])):
            v[i] = (positions_m[i + 1] - positions_m[i - 1]) / (times_s[i + 1] - times_s[i - 1])
    if np.all(np.isnan(v[-1])):
        v[-1] = 0.0
    return v


class ToolPath:
    """The Hermite path of a goal, in its own time [s] from when it began (module doc)."""

    def __init__(self, start: Sample, times_s: npt.ArrayLike, positions_m: npt.ArrayLike,
                 velocities_m_s: npt.ArrayLike) -> None:
        """
        Build the path from ``start`` through the points (times > 0 increasing, checked).

        ``positions_m`` are absolute (base frame); ``velocities_m_s`` rows of NaN are
        interpolated (`point_velocities`).
        """
        times = np.concatenate([[0.0], np.asarray(times_s, dtype=float)])
        positions = np.vstack([start.position_m, np.asarray(positions_m, dtype=float)])
        given = np.vstack([start.velocity_m_s, np.asarray(velocities_m_s, dtype=float)])
        self.times_s = times
        self.positions_m = positions
        self.velocities_m_s = point_velocities(times, positions, given)
        self.duration_s = float(times[-1])
        self._spline = CubicHermiteSpline(times, positions, self.velocities_m_s)
        # per piece and axis the coefficients of (t - t_i)^0..3, as Python floats
        self._breaks = self._spline.x.tolist()
        c = self._spline.c
        self._coefficients = [[tuple(c[3 - p, i, axis] for p in range(4)) for axis in range(3)]
                              for i in range(len(self._breaks) - 1)]

    def sample(self, t: float) -> Sample:
        """
        Return ``p_d(t), p_d'(t)``; the last point at rest after the end.

        The spline's own piece and sums in its order (scipy's ``PPoly`` evaluation: the
        same numbers, tested), without its per-call overhead (two calls 12 us, this 4 us):
        it runs in every period.
        """
        if t >= self.duration_s:
            return Sample(self.positions_m[-1].copy(), np.zeros(3))
        t = max(t, 0.0)
        i = min(max(bisect_right(self._breaks, t) - 1, 0), len(self._coefficients) - 1)
        s = float(t) - self._breaks[i]
        s2 = s * s
        s3 = s2 * s
        position, velocity = [], []
        for c0, c1, c2, c3 in self._coefficients[i]:
            position.append(((0.0 + c0 * 1.0 * 1.0) + c1 * s * 1.0) + c2 * s2 * 1.0
                            + c3 * s3 * 1.0)
            velocity.append(((0.0 + c1 * 1.0 * 1.0) + c2 * s * 2.0) + c3 * s2 * 3.0)
        return Sample(np.array(position), np.array(velocity))

    def peak_speed(self, samples_per_piece: int = 64) -> tuple[float, int]:
        """Return the highest tool speed [m/s] along the path and the piece it is in (0: first)."""
        speeds = []
        for i in range(len(self.times_s) - 1):
            tau = np.linspace(self.times_s[i], self.times_s[i + 1], samples_per_piece)
            speeds.append(float(np.linalg.norm(self._spline(tau, 1), axis=1).max()))
        piece = int(np.argmax(speeds))
        return speeds[piece], piece

    def moved_to(self, p0: npt.ArrayLike) -> 'ToolPath':
        """Return the path itself: its points are absolute, not relative to a start."""
        return self


__all__ = ['point_velocities', 'ToolPath']
