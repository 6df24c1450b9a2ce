"""
The control step's time budget: measured before a run, and watched while it runs.

`measure_step` times the whole period (`ControlLoop.step`: the input gate, the
prediction, the controller, the metrics) on this machine, in the calling thread, at the
configured start pose on a simulated clock; `StepBudget.refusal` says whether its 99th
percentile fits ``step_budget`` T, and which rate would. `OverloadMonitor` counts the
periods that overran (ran longer than T, or were skipped) in the last seconds.
"""

from __future__ import annotations

from collections import deque
import gc
import time
from typing import NamedTuple

import numpy as np

from .faults import Fault, FaultName
from ..stats import distribution

OVERLOAD_WINDOW_S = 2.0
"""Overruns are counted over this long [s]."""
OVERLOAD_SHARE = 0.01
"""More than this share of the window's periods overran: ``overloaded``."""


class StepBudget(NamedTuple):
    """The measured step against its budget (seconds)."""

    median_s: float
    p99_s: float
    budget_s: float                    # step_budget T
    period_s: float
    step_budget: float

    @property
    def max_rate_hz(self) -> float:
        """Return the highest rate whose budget this step's p99 fits [Hz]."""
        return self.step_budget / self.p99_s

    def refusal(self) -> str:
        """Return why the step does not fit its budget, or ''."""
        if self.p99_s <= self.budget_s:
            return ''
        return (f'the control step takes {self.p99_s * 1e3:.3f} ms (p99; median '
                f'{self.median_s * 1e3:.3f} ms) on this machine, more than step_budget '
                f'{self.step_budget:g} of the period T = {self.period_s * 1e3:g} ms; this '
                f'controller holds at most {self.max_rate_hz:.0f} Hz here (lower rate_hz, or '
                'allow_overload: true to run regardless)')


def measure_step(loop, samples: int = 200) -> StepBudget:
    """
    Time ``samples`` periods of a scratch `ControlLoop` ``loop`` tracking from its start pose.

    ``loop`` is used up: started at ``initial_joint_positions`` on a simulated clock, it
    is fed the joint states of an arm that executes each command exactly,
    ``theta_{k+1} = theta_k + theta_dot_k T``, so that the periods timed are the periods
    of a run. (An arm left at its start pose would fall behind the trajectory until the
    QP's error bound has no solution, after about 3 s, and the periods timed would be
    failed solves of ``3 max_iter`` iterations, not the step.) Each `ControlLoop.step` is
    timed by the thread's CPU clock, what the step costs this machine, whatever else runs
    beside it at start-up (a preemption then is no property of the step;
    `OverloadMonitor` watches the wall clock while running), with automatic garbage
    collection off, as the node runs its periods (`QuietCollector` collects between
    them). The first tenth, caches warming, is left out.
    """
    config = loop.config
    T = config.dt_s
    q = np.array(config.initial_joint_positions, dtype=float)
    times = []
    collecting = gc.isenabled()
    gc.disable()
    try:
        for k in range(samples + samples // 10):
            now = k * T
            loop.on_joint_state(loop.joints, q, int(now * 1e9), now)
            if k == 0 and not config.autostart:
                loop.start(now)
            started = time.thread_time()
            output = loop.step(now)
            times.append(time.thread_time() - started)
            q = q + output.theta_dot * T
    finally:
        if collecting:
            gc.enable()
    stats = distribution(times[samples // 10:])
    return StepBudget(stats['median'], stats['p99'], config.step_budget * T, T,
                      config.step_budget)


class OverloadMonitor:
    """Which share of the last `OVERLOAD_WINDOW_S` of periods overran, as a fault."""

    def __init__(self, period_s: float, window_s: float = OVERLOAD_WINDOW_S,
                 share: float = OVERLOAD_SHARE) -> None:
        self.period_s, self.window_s, self.share = period_s, window_s, share
        self._periods: deque = deque()     # (time [s], periods it stands for, overran)
        self._count = self._overran = 0

    def add(self, now_s: float, busy_s: float, skipped: int) -> Fault | None:
        """Record a period that took ``busy_s`` after ``skipped`` skipped ones; the fault."""
        overran = skipped + int(busy_s > self.period_s)
        self._periods.append((now_s, skipped + 1, overran))
        self._count += skipped + 1
        self._overran += overran
        while self._periods and self._periods[0][0] < now_s - self.window_s:
            _, count, late = self._periods.popleft()
            self._count -= count
            self._overran -= late
        if self._overran <= self.share * max(self._count, 1):
            return None
        return Fault(FaultName.OVERLOADED, (
            f'{self._overran} of the last {self._count} periods overran their '
            f'{self.period_s * 1e3:g} ms ({100.0 * self._overran / self._count:.1f} %, more '
            f'than {100.0 * self.share:g} %): this machine does not hold rate_hz'))


__all__ = ['measure_step', 'OverloadMonitor', 'StepBudget']
