r"""
Hysteresis between the QP and its fallback (doc/error_bound.md section 5).

A QP that fails or runs out of time in one period often does so again soon after (a
busy processor, a hard stretch of the path). Taking its command again the first period
it solves makes the command alternate between the QP's and the closed form's, period by
period. So the fallback is held after a failure that recurs, and the longer the more it
recurs (a back-off):

.. math:: h \leftarrow \min(H, \max(h_0, 2h)),\quad H = \mathrm{round}(t_h / T)

on a failure within ``max(h_0, h)`` solved periods of the one before (``h_0`` =
`RECURRENCE_PERIODS`); the fallback then goes on through the next ``h`` periods the QP
solves (it is still solved, its solution not used). An isolated failure (the first, or
one after a longer clean stretch) takes the fallback for its own period only and sets
``h`` back to 0: an occasional time-out on a busy machine costs one period. ``t_h`` is
the parameter ``qp_fallback_hold`` [s], ``T`` the period [s]; ``t_h = 0``: the failed
period only (FORMULATION section 6, the paper's method).
"""

from __future__ import annotations

RECURRENCE_PERIODS = 2
"""``h_0``: a failure within this many solved periods of the last recurs (or ``h``)."""


class FallbackHold:
    """Decides, period by period, whether the QP's solution is used (module doc)."""

    periods: int                       # H, the longest hold [periods]
    hold: int                          # h, the hold after the last recurrence [periods]
    remaining: int                     # solved periods still held
    since: float                       # solved periods since the last failure

    def __init__(self, hold_s: float, dt_s: float) -> None:
        """Hold for at most ``round(hold_s / dt_s)`` solved periods (``hold_s`` [s])."""
        self.periods = max(0, int(round(hold_s / dt_s)))
        self.reset()

    def reset(self) -> None:
        """Forget any failure: a new run uses the QP from its first period."""
        self.hold = self.remaining = 0
        self.since = float('inf')

    def failed(self) -> None:
        """Record a period in which the QP gave no command (failure or time-out)."""
        if self.since <= max(RECURRENCE_PERIODS, self.hold):
            self.hold = min(self.periods, max(RECURRENCE_PERIODS, 2 * self.hold))
        else:
            self.hold = 0
        self.remaining = self.hold
        self.since = 0

    def use_solution(self) -> bool:
        """Record a solved period; return whether its solution is to be used."""
        self.since += 1
        if self.remaining == 0:
            return True
        self.remaining -= 1
        return False

    def reason(self) -> str:
        """Return why a solved period's command is the fallback's (for the status detail)."""
        return (f'held after a recurring QP failure: solved {self.hold - self.remaining} of '
                f'{self.hold} periods in a row, its command used from the next')


__all__ = ['FallbackHold', 'RECURRENCE_PERIODS']
