"""
A fixed-rate loop that owns its timing and serves the node's ROS callbacks in between.

An rclpy timer starts its callback only after the executor has woken and rebuilt its
wait set in Python: measured here at 500 Hz, a median 0.25-0.3 ms after the period
began (more than 10 % of a 2 ms period) in most periods. `spin_periodic` sleeps to each
period's start itself (``clock_nanosleep`` with a 1 us timer slack) and runs the
executor only until ``margin_s`` before it, so a joint-state or service callback never
delays a period; a callback that arrives inside the margin runs right after the period.
"""

from __future__ import annotations

import ctypes
import math
import sys
import time
from typing import Callable

from rclpy.executors import Executor

PR_SET_TIMERSLACK = 29
TIMER_SLACK_NS = 1000
"""Linux adds up to 50 us of slack to every sleep by default; 1 us here."""


STARVED_PERIODS = 2
"""After this many periods in a row without quiet time, callbacks run anyway (one)."""


def reduce_timer_slack() -> bool:
    """Ask Linux for a 1 us timer slack for this thread; return whether it took effect."""
    if not sys.platform.startswith('linux'):
        return False
    try:
        return ctypes.CDLL(None).prctl(PR_SET_TIMERSLACK, TIMER_SLACK_NS, 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def margin_for(period_s: float) -> float:
    """Return the quiet time [s] kept before each period: a quarter period, at most 0.5 ms."""
    return min(0.25 * period_s, 0.5e-3)


def spin_periodic(executor: Executor, period_s: float,
                  on_period: Callable[[float, float, int], None],
                  keep_going: Callable[[], bool]) -> None:
    """
    Call ``on_period(scheduled_s, started_s, skipped)`` every ``period_s`` until told to stop.

    Times are ``time.monotonic()`` [s]; ``skipped`` counts the periods that were
    dropped because the previous one overran them. Between periods the executor's
    callbacks run. Returns when ``keep_going()`` is False; KeyboardInterrupt (Ctrl-C,
    SIGTERM with the package's handlers) propagates.
    """
    reduce_timer_slack()
    margin = margin_for(period_s)
    scheduled = time.monotonic() + period_s
    starved = 0                       # periods in a row with no time left for callbacks
    while keep_going():
        if starved >= STARVED_PERIODS:
            executor.spin_once(timeout_sec=0.0)        # overrunning: still take the input
            starved = 0
        starved += 1
        while True:
            quiet = scheduled - margin - time.monotonic()
            if quiet <= 0.0:
                break
            executor.spin_once(timeout_sec=quiet)
            starved = 0
        remaining = scheduled - time.monotonic()
        if remaining > 0.0:
            time.sleep(remaining)
        started = time.monotonic()
        skipped = max(math.floor((started - scheduled) / period_s), 0)
        scheduled += skipped * period_s
        on_period(scheduled, started, skipped)
        scheduled += period_s
