"""
One OSQP problem set up once and then updated and re-solved every period.

`osqp.OSQP` (osqp 1.x) spends about 70 us of Python per period on top of a 30 us solve
of our 13-variable problem: ``update`` clips ``l`` and ``u`` to ``OSQP_INFTY`` with a
constant look-up each call, and ``solve`` copies every field of the solver's info into
a new namespace. `PeriodicQP` keeps the wrapper for the set-up and drives the solver
object the wrapper itself calls (its ``_solver`` attribute) for the per-period update
and solve. Where a future osqp release lacks that attribute, it falls back to the
wrapper's public calls, with the same results (tested).

OSQP catches SIGINT while it solves (its own handler, in place for the solve) and ends
the solve "interrupted"; the signal never reaches the process's handler. `PeriodicQP`
raises it again after such a solve, so a Ctrl-C or a launcher's stop that lands inside
a solve still stops the node (which then sends its zero command).
"""

from __future__ import annotations

import signal
from typing import NamedTuple

import numpy as np
import osqp

INFINITY = osqp.constant('OSQP_INFTY')
"""OSQP's infinity (1e30): bounds beyond it are clipped to it by OSQP itself."""


class Solution(NamedTuple):
    """What a period needs from a solve."""

    solved: bool
    status: str          # OSQP's status text, e.g. 'solved', 'maximum iterations reached'
    x: np.ndarray
    out_of_time: bool = False      # stopped by the run-time limit


TIME_LIMIT_REACHED = osqp.SolverStatus.OSQP_TIME_LIMIT_REACHED
INTERRUPTED = osqp.SolverStatus.OSQP_SIGINT


class PeriodicQP:
    """
    ``min 1/2 x^T P x + q^T x  s.t.  l <= A x <= u``, fixed P and sparsity of A.

    ``time_limit_s`` > 0 stops a solve after that long (OSQP's ``time_limit``, checked
    every iteration); the `Solution` is then not solved and says ``out_of_time``.
    """

    def __init__(self, P, q, A, lower, upper, direct: bool = True, time_limit_s: float = 0.0,
                 **settings) -> None:
        if time_limit_s > 0.0:
            settings['time_limit'] = time_limit_s
        self._wrapper = osqp.OSQP()
        self._wrapper.setup(P, q, A, np.clip(lower, -INFINITY, INFINITY),
                            np.clip(upper, -INFINITY, INFINITY), **settings)
        self._direct = getattr(self._wrapper, '_solver', None) if direct else None

    def warm_start(self, x: np.ndarray, y: np.ndarray) -> None:
        """Start the next solve from primal ``x`` and dual ``y``."""
        self._wrapper.warm_start(x=x, y=y)

    def solve(self, q: np.ndarray, lower: np.ndarray, upper: np.ndarray,
              A_x: np.ndarray, P_x: np.ndarray | None = None) -> Solution:
        """
        Update ``q``, the bounds ``l``, ``u``, the values of ``A`` and ``P`` (CSC order), solve.

        The bounds must lie within ±`INFINITY` (the caller keeps its infinite bounds
        at ±`INFINITY`). ``P_x`` None keeps ``P`` as it is.
        """
        if self._direct is None:
            if P_x is not None:
                self._wrapper.update(Px=P_x)
            self._wrapper.update(q=q, l=lower, u=upper, Ax=A_x)
            result = self._wrapper.solve(raise_error=False)
            return _solution(result.info, result.x)
        solver = self._direct
        solver.update_data_vec(q=q, l=lower, u=upper)
        solver.update_data_mat(P_x=P_x, P_i=None, A_x=A_x, A_i=None)
        solver.solve()
        return _solution(solver.info, solver.solution.x)


def _solution(info, x: np.ndarray) -> Solution:
    """Return the `Solution` of a solve's info; pass on a SIGINT the solve caught."""
    if info.status_val == INTERRUPTED:
        signal.raise_signal(signal.SIGINT)
    return Solution(info.status_val == osqp.SolverStatus.OSQP_SOLVED, info.status, x,
                    info.status_val == TIME_LIMIT_REACHED)
