r"""
Hysteresis between the QP and its fallback (doc/error_bound.md section 5).

A QP that fails or runs out of time in one period often does so again soon after (a
busy processor, a hard stretch of the path). Taking its command again the first period
it solves makes the command alternate between the QP's and the closed form's, period by
period. A failure within ``H`` solved periods of the one before is such a recurrence:
after it the fallback is kept until the QP has solved ``H`` periods in a row (it is
still solved every period, its solution is not used):

.. math:: H = \mathrm{round}(t_h / T)

with ``t_h`` the parameter ``qp_fallback_hold`` [s] and ``T`` the period [s]. A failure
while held starts the count again. An isolated failure (the first, or one more than
``H`` solved periods after the last) takes the fallback for its own period only: an
occasional time-out on a busy machine costs one period, not ``H``. ``t_h = 0``: the
fallback for the failed period only (FORMULATION section 6, the paper's method). Two
switches at most for each failure at least ``H`` solved periods apart, and one episode
for failures closer together: a run of ``P`` periods switches at most
``2 P / (H + 1) + 1`` times, whatever the pattern of failures.
"""

from __future__ import annotations


class FallbackHold:
    """Counts the QP's solved periods since its last failure; says whether to use it."""

    periods: int
    remaining: int
    since: float                       # solved periods since the last failure

    def __init__(self, hold_s: float, dt_s: float) -> None:
        """Hold for ``round(hold_s / dt_s)`` solved periods after a failure (``hold_s`` [s])."""
        self.periods = max(0, int(round(hold_s / dt_s)))
        self.reset()

    def reset(self) -> None:
        """Forget any failure: a new run uses the QP from its first period."""
        self.remaining = 0
        self.since = float('inf')

    def failed(self) -> None:
        """Record a period in which the QP gave no command (failure or time-out)."""
        recurring = self.since <= self.periods
        self.remaining = self.periods if recurring else 0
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
        return (f'held after a QP failure: solved {self.periods - self.remaining} of '
                f'{self.periods} periods in a row, its command used from the next')


__all__ = ['FallbackHold']
