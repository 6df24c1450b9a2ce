"""
The live loop's step offline: `ControlLoop.step` on a simulated clock, timed as live.

``bench --node`` compares the step time the node reports (``step_time_ms``: the whole of
`ControlLoop.step`, the input gate, the prediction, the controller, the reported error and
the metrics) against the same step of the same configuration in one process without ROS,
the arm moving by exactly the command and its joint state half a period old, as the mock
gives it. `loop_step_times` runs it back-to-back, or ``paced``: sleeping to each period's
deadline as the node does between periods, which on a shared virtual machine alone makes
the same step slower (its code and data are no longer in the CPU's caches when it runs).
"""

from __future__ import annotations

import threading
import time
from typing import Callable

import numpy as np

from ..params import ControllerConfig
from ..runtime.control_loop import ControlLoop
from ..runtime.realtime import poll_idle_cpus, reduce_timer_slack, set_thread_priority
from ..stats import distribution

WARM_UP_PERIODS = 50
"""Periods run before the timed ones (caches, the first solves)."""
OFFLINE_S = 2.0
"""`offline_steps` times this many seconds of periods ..."""
OFFLINE_MIN_PERIODS = 500
"""... and at least this many."""


def loop_step_times(config: ControllerConfig, periods: int, *, paced: bool = False,
                    clock: Callable[[], float] = time.monotonic,
                    sleep: Callable[[float], None] = time.sleep) -> np.ndarray:
    """
    Return the time of ``periods`` steps of a live `ControlLoop` tracking its path [s].

    ``config`` as the node's (``autostart`` on); ``paced``: each step starts at its
    period's deadline on ``clock`` (``sleep`` to it), else right after the one before.
    The step is timed by ``time.perf_counter`` around `ControlLoop.step`, as the node's
    ``step_time_ms`` is timed inside it.
    """
    loop = ControlLoop(config.with_values(autostart=True), live=True)
    T = config.dt_s
    q = np.array(config.initial_joint_positions, dtype=float)
    reported = q.copy()
    times = np.empty(periods)
    if paced:
        reduce_timer_slack()
    start = clock() + T
    for k in range(-WARM_UP_PERIODS, periods):
        now = (k + WARM_UP_PERIODS) * T
        if paced:
            remaining = start + (k + WARM_UP_PERIODS) * T - clock()
            if remaining > 0.0:
                sleep(remaining)
        measured = now - 0.5 * T
        loop.on_joint_state(loop.joints, reported.tolist(), int(measured * 1e9), now,
                            measured)
        started = time.perf_counter()
        output = loop.step(now)
        took = time.perf_counter() - started
        if k >= 0:
            times[k] = took
        reported = q.copy()
        q = q + output.theta_dot * T
    return times


def offline_steps(config: ControllerConfig, priority: int) -> dict:
    """
    Time the node's step of ``config`` in this process (`loop_step_times`); stats [ms].

    Back-to-back and paced to the rate, on a thread of ``priority`` (SCHED_FIFO; 0: the
    normal scheduler) as the controller's; with ``poll_idle`` in ``config``, idle CPUs
    poll from now on, for the rest of the process (`poll_idle_cpus`), as the node's do.
    """
    periods = max(int(OFFLINE_S * config.rate_hz), OFFLINE_MIN_PERIODS)
    result = {}

    def run() -> None:
        if priority:
            set_thread_priority(priority)        # a refusal leaves it normal, as the node
        if config.values.get('poll_idle'):
            poll_idle_cpus()
        result['step'] = distribution(loop_step_times(config, periods), 1e3)
        result['step_paced'] = distribution(loop_step_times(config, periods, paced=True), 1e3)
    thread = threading.Thread(target=run)
    thread.start()
    thread.join()
    return {**result, 'periods': periods}


__all__ = ['loop_step_times', 'offline_steps', 'WARM_UP_PERIODS']
