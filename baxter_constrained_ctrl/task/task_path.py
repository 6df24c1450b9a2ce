r"""
A run's desired path on its task clock: pieces in turn, each from a switch time on.

.. math:: p_d(t) = \mathrm{piece}_k(t - t_k),\quad t_k \le t < t_{k+1}

(``t`` [s] on the run's task clock, which stops while the run is paused). A new piece
begins at ``t_k`` from ``p_d(t_k)``, ``p_d'(t_k)`` of the pieces before it, so the path
is continuous in position and velocity. `StopAlong` is the piece that brings the
desired point to rest along the path it was on.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from ..trajectory import Sample, Trajectory

ACCELERATION_STEP_S = 1e-3
"""Half-width of the central difference that estimates ``p_d''`` at a switch [s]."""
KEEP_S = 10.0
"""Pieces that ended this long before a switch are dropped (a stream adds many) [s]."""


class TaskPath:
    """
    The run's pieces, sampled on the task clock (module doc); a `Trajectory`.

    ``duration_s``: where the newest piece ends the run (a built-in path: ``ends_run``),
    its end; else infinite (the node holds the end point until the next task).
    """

    def __init__(self, first: Trajectory, ends_run: bool = True) -> None:
        self._starts: list[float] = [0.0]
        self._pieces: list[Trajectory] = [first]
        self._ends_run = ends_run

    @property
    def duration_s(self) -> float:
        """Return when the run ends on the task clock [s] (inf: it holds its last point)."""
        return self._starts[-1] + self._pieces[-1].duration_s if self._ends_run else math.inf

    def _index(self, t: float) -> int:
        for k in range(len(self._starts) - 1, 0, -1):
            if t >= self._starts[k]:
                return k
        return 0

    def sample(self, t: float) -> Sample:
        """Return ``p_d(t), p_d'(t)``."""
        k = self._index(t)
        return self._pieces[k].sample(t - self._starts[k])

    def acceleration(self, t: float) -> np.ndarray:
        """Return ``p_d''(t)`` [m/s^2] by a central difference of ``p_d'``."""
        h = ACCELERATION_STEP_S
        return (self.sample(t + h).velocity_m_s - self.sample(t - h).velocity_m_s) / (2 * h)

    def switch(self, t: float, build: Callable[[Sample, np.ndarray], Trajectory],
               ends_run: bool = False) -> Trajectory:
        """
        Begin a new piece at task time ``t`` [s]: ``build(state, acceleration)``.

        ``state`` and ``acceleration`` are the path's at ``t`` (position [m], velocity
        [m/s], acceleration [m/s^2]); pieces that began after ``t`` are dropped.
        ``ends_run``: the run ends when this piece does (a built-in path).
        """
        state, acceleration = self.sample(t), self.acceleration(t)
        while len(self._starts) > 1 and self._starts[-1] > t:
            self._starts.pop()
            self._pieces.pop()
        piece = build(state, acceleration)
        while len(self._starts) > 1 and self._starts[1] < t - KEEP_S:
            del self._starts[0], self._pieces[0]
        self._starts.append(t)
        self._pieces.append(piece)
        self._ends_run = ends_run
        return piece

    def frozen(self) -> 'TaskPath':
        """Return a copy that later switches do not change."""
        copy = TaskPath(self._pieces[0])
        copy._starts, copy._pieces = list(self._starts), list(self._pieces)
        copy._ends_run = self._ends_run
        return copy

    def moved_to(self, p0) -> 'TaskPath':
        """Return the path itself: its pieces already begin where the tool was."""
        return self


class StopAlong:
    r"""
    Come to rest along ``path`` from its time ``t0`` within ``stop_time`` ``T_s`` [s].

    .. math:: s(\tau) = t_0 + T_s\,\phi(\tau / T_s),\quad
              \phi(x) = x - x^3 + \tfrac12 x^4,\quad
              p_d(\tau) = p(s(\tau)),\quad
              p_d'(\tau) = (1 - 3x^2 + 2x^3)\, p'(s(\tau))

    for ``tau < T_s`` (``x = tau / T_s``); then it holds ``p(t0 + T_s / 2)``. The path's
    speed falls to zero along a smoothstep, its rate of change zero at both ends: the
    deceleration begins and ends without a step (at most 1.5 times the linear fall's
    ``|p'| / T_s``, at ``x = 1/2``), so an arm that lags its commands (a velocity
    servo) comes to rest with the point instead of after it. The point never leaves the
    path and travels the path time ``T_s / 2``, as the linear fall would.
    """

    def __init__(self, path: Trajectory, t0: float, stop_time_s: float) -> None:
        self._path, self._t0, self.duration_s = path, t0, float(stop_time_s)

    def sample(self, tau: float) -> Sample:
        """Return ``p_d(tau), p_d'(tau)``."""
        T = self.duration_s
        if T <= 0.0:
            return Sample(self._path.sample(self._t0).position_m, np.zeros(3))
        x = min(max(tau, 0.0), T) / T
        on_path = self._path.sample(self._t0 + T * (x - x ** 3 + 0.5 * x ** 4))
        return Sample(on_path.position_m, (1.0 - 3.0 * x * x + 2.0 * x ** 3)
                      * on_path.velocity_m_s)

    def moved_to(self, p0) -> 'StopAlong':
        """Return the stop itself (absolute positions)."""
        return self


__all__ = ['StopAlong', 'TaskPath']
