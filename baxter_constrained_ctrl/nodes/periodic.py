"""
A fixed-rate loop that owns its timing and serves the node's ROS callbacks in between.

An rclpy timer starts its callback only after the executor has woken and rebuilt its
wait set in Python: measured here at 500 Hz, a median 0.25-0.3 ms after the period
began (more than 10 % of a 2 ms period) in most periods. `spin_periodic` sleeps to each
period's start itself (``clock_nanosleep`` with a 1 us timer slack) and runs the
executor only until ``margin_s`` before it, so a joint-state or service callback never
delays a period; a callback that arrives inside the margin runs right after the period.

An overrun is handled as ros2_control's controller_manager does: the periods it covered
are skipped (the next one starts on the absolute grid), counted, and reported in one
warning at most every `OVERRUN_WARNING_INTERVAL_S` (`OverrunLog`), outside the period.
`QuietCollector` keeps the garbage collector out of the periods, and `QuietTasks` the
node's housekeeping (markers, the graph check, Baxter's announcements): both run in the
quiet time right after a period, when there is room for them. As rclpy timers they fired
whenever they fell due, also just before a period began: a 0.3-0.5 ms marker publication
then delayed it.
"""

from __future__ import annotations

import gc
import math
import time
from typing import Callable, Iterable

from rclpy.executors import Executor

from ..runtime.realtime import reduce_timer_slack

STARVED_PERIODS = 2
"""After this many periods in a row without quiet time, callbacks run anyway (one)."""
LATE_DRAIN_CALLBACKS = 16
"""A period late by a period or more first runs up to this many queued callbacks."""
OVERRUN_WARNING_INTERVAL_S = 1.0
"""Skipped periods are reported at most this often, with their count."""


class OverrunLog:
    """Count skipped periods; report them through ``warn`` at most once per ``interval_s``."""

    total: int
    """Periods skipped since the loop began."""

    def __init__(self, warn: Callable[[str], None] | None, period_s: float,
                 interval_s: float = OVERRUN_WARNING_INTERVAL_S) -> None:
        self.total = 0
        self._warn, self._period_s, self._interval_s = warn, period_s, interval_s
        self._pending = 0
        self._last_warning_s = -math.inf

    def add(self, skipped: int, now_s: float) -> None:
        """Count ``skipped`` periods at ``now_s`` [s]; warn if due and anything is pending."""
        self.total += skipped
        self._pending += skipped
        if self._pending and now_s - self._last_warning_s >= self._interval_s:
            if self._warn is not None:
                self._warn(f'overrun: {self._pending} period(s) of {self._period_s * 1e3:g} ms '
                           f'skipped since the last warning, {self.total} in all (the period '
                           'took longer than its time; the next one started on the grid)')
            self._pending = 0
            self._last_warning_s = now_s


class QuietCollector:
    """
    The garbage collector, run only between periods and only when it fits (a context).

    CPython collects whenever tracked allocations outnumber deallocations by 700, at
    whatever line that happens, inside a period too; a full collection took 42 ms in a
    4000-step run here. Inside the ``with`` block automatic collection is off; called
    after each period with the quiet time left [s], it runs the collection CPython would
    have run by now (the youngest generation whose count passed its threshold) if the
    quiet time is at least twice what that generation's last collection took. Young
    garbage that piles up past `FORCE_FACTOR` thresholds is collected regardless.
    """

    FORCE_FACTOR = 20
    collections: list[int]
    """Collections run, by generation."""
    worst_s: list[float]
    """Longest collection seen, by generation [s]."""

    def __init__(self, clock: Callable[[], float] = time.perf_counter) -> None:
        self._clock = clock
        self._cost_s = [0.1e-3, 0.2e-3, 1e-3]      # first guesses, replaced when measured
        self.collections = [0, 0, 0]
        self.worst_s = [0.0, 0.0, 0.0]
        self._was_enabled = gc.isenabled()

    def __enter__(self) -> 'QuietCollector':
        """Turn automatic collection off."""
        self._was_enabled = gc.isenabled()
        gc.disable()
        return self

    def __exit__(self, *exc) -> None:
        """Turn automatic collection back on, if it was."""
        if self._was_enabled:
            gc.enable()

    def due(self) -> int | None:
        """Return the generation CPython would collect now, or None."""
        counts, thresholds = gc.get_count(), gc.get_threshold()
        for generation in (2, 1, 0):
            if thresholds[generation] and counts[generation] >= thresholds[generation] and (
                    generation == 0 or counts[0] >= thresholds[0]):
                return generation
        return None

    def __call__(self, quiet_s: float) -> None:
        """Collect what is due if it fits in ``quiet_s`` [s] (or young garbage piled up)."""
        generation = self.due()
        if generation is None:
            return
        if 2.0 * self._cost_s[generation] > quiet_s:
            if gc.get_count()[0] < self.FORCE_FACTOR * gc.get_threshold()[0]:
                return
            generation = 0
        started = self._clock()
        gc.collect(generation)
        took = self._clock() - started
        self._cost_s[generation] = took
        self.collections[generation] += 1
        self.worst_s[generation] = max(self.worst_s[generation], took)


class QuietTasks:
    """
    Callbacks due every so often, run between periods: each when due and when it fits.

    Called after each period with the quiet time left [s], it runs the task that fell
    due first, if its last duration fits in that time, or regardless once it is
    `LATE_FRACTION` of its own period late (the graph check, every 0.5 s, is never more
    than 0.1 s and a control period late), and returns the quiet time left. One task
    per call: the next one waits for the next period's quiet time.
    """

    FIRST_GUESS_S = 0.5e-3
    LATE_FRACTION = 0.2

    def __init__(self, tasks: Iterable[tuple[float, Callable[[], None]]],
                 clock: Callable[[], float] = time.monotonic) -> None:
        self._clock = clock
        now = clock()
        # [period, task, due, last duration]
        self._tasks = [[float(period), task, now + period, self.FIRST_GUESS_S]
                       for period, task in tasks]
        self.runs = [0] * len(self._tasks)
        """Times each task ran, in the order given."""

    def __call__(self, quiet_s: float) -> float:
        """Run the task due first if it fits in ``quiet_s`` [s] or is late; return what is left."""
        if not self._tasks:
            return quiet_s
        now = self._clock()
        i = min(range(len(self._tasks)), key=lambda k: self._tasks[k][2])
        entry = self._tasks[i]
        period, task, due, cost = entry
        if now < due or (cost > quiet_s and now < due + self.LATE_FRACTION * period):
            return quiet_s
        task()
        took = self._clock() - now
        entry[2], entry[3] = now + period, took
        self.runs[i] += 1
        return quiet_s - took


def margin_for(period_s: float) -> float:
    """Return the quiet time [s] kept before each period: a quarter period, at most 0.5 ms."""
    return min(0.25 * period_s, 0.5e-3)


def spin_periodic(executor: Executor, period_s: float,
                  on_period: Callable[[float, float, int], None],
                  keep_going: Callable[[], bool], *,
                  clock: Callable[[], float] = time.monotonic,
                  sleep: Callable[[float], None] = time.sleep,
                  between: Callable[[float], None] | None = None,
                  warn: Callable[[str], None] | None = None) -> OverrunLog:
    """
    Call ``on_period(scheduled_s, started_s, skipped)`` every ``period_s`` until told to stop.

    Times are ``clock()`` [s] (``time.monotonic`` unless a test gives its own, with the
    ``sleep`` that advances it); ``skipped`` counts the periods that were dropped because
    the previous one overran them, reported through ``warn`` at most once a second
    (`OverrunLog`). After each period ``between(quiet_s)`` is called with the quiet time
    left before the margin (e.g. a `QuietCollector`); then the executor's callbacks run.
    Returns the overrun count when ``keep_going()`` is False; KeyboardInterrupt (Ctrl-C,
    SIGTERM with the package's handlers) propagates.
    """
    reduce_timer_slack()
    margin = margin_for(period_s)
    overruns = OverrunLog(warn, period_s)
    scheduled = clock() + period_s
    starved = 0                       # periods in a row with no time left for callbacks
    while keep_going():
        if starved >= STARVED_PERIODS:
            executor.spin_once(timeout_sec=0.0)        # overrunning: still take the input
            starved = 0
        starved += 1
        while True:
            quiet = scheduled - margin - clock()
            if quiet <= 0.0:
                break
            executor.spin_once(timeout_sec=quiet)
            starved = 0
        remaining = scheduled - clock()
        if remaining > 0.0:
            sleep(remaining)
        started = clock()
        skipped = max(math.floor((started - scheduled) / period_s), 0)
        if skipped:
            # late by a period or more (an overrun, a stall of the machine): what arrived
            # meanwhile is still queued; take it first, or the period judges it stale
            for _ in range(LATE_DRAIN_CALLBACKS):
                executor.spin_once(timeout_sec=0.0)
            started = clock()
            skipped = max(math.floor((started - scheduled) / period_s), 0)
        scheduled += skipped * period_s
        on_period(scheduled, started, skipped)
        scheduled += period_s
        now = clock()
        overruns.add(skipped, now)
        if between is not None:
            between(scheduled - margin - now)
    return overruns
