"""
``bench --node --goal``: a FollowToolPath goal sent halfway through the measurement.

The periods before it track the built-in path, those while it runs the goal; the bench
compares the control step of the two (the goal's feedback is published between periods,
so it must not lengthen the step). The goal is a relative circle of `CIRCLE_RADIUS_M`
through `CIRCLE_POINTS` points, without path tolerance (a benchmark load, not a test of
the tracking), sent by `PathSender` from a node of its own on a thread of its own.
"""

from __future__ import annotations

import math
import threading
import time
from typing import Callable

import numpy as np

from .send_path import PathSender
from ..offline.live_timing import stats
from ..task import ToolPathGoal

CIRCLE_RADIUS_M = 0.01
CIRCLE_POINTS = 16


def circle_goal(duration_s: float) -> ToolPathGoal:
    """Return a relative circle of `CIRCLE_RADIUS_M` through its start lasting ``duration_s``."""
    times = np.linspace(duration_s / CIRCLE_POINTS, duration_s, CIRCLE_POINTS)
    phase = 2.0 * math.pi * times / duration_s
    offsets = CIRCLE_RADIUS_M * np.column_stack(
        [np.cos(phase) - 1.0, np.sin(phase), np.zeros_like(phase)])
    return ToolPathGoal(times_s=times, positions_m=offsets,
                        velocities_m_s=np.full_like(offsets, np.nan), relative=True,
                        path_tolerance_m=-1.0)


class GoalRun:
    """
    Send one goal at a time given, from a thread; note the metrics count at its edges.

    ``count()`` returns how many metrics messages the bench has received: the periods
    with the goal active are those between ``accepted_at`` and ``ended_at`` (counts).
    """

    def __init__(self, context, count: Callable[[], int]) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self._node = rclpy.create_node('baxter_ctrl_bench_goal', context=context)
        self._sender = PathSender(self._node)
        self._executor = SingleThreadedExecutor(context=context)
        self._executor.add_node(self._node)
        self._spinner = threading.Thread(target=self._executor.spin, daemon=True)
        self._spinner.start()
        self._count = count
        self._thread: threading.Thread | None = None
        self.sent_at = self.accepted_at = self.ended_at = None
        self.result: dict | None = None
        self.error = ''

    def send_at(self, when_s: float, goal: ToolPathGoal) -> None:
        """Send ``goal`` at ``when_s`` (monotonic [s]), from a thread."""
        def run() -> None:
            try:
                self._sender.wait_for_server()
                time.sleep(max(when_s - time.monotonic(), 0.0))
                self.sent_at = self._count()
                self.result = self._sender.run(goal, on_feedback=self._on_feedback)
                self.ended_at = self._count()
            except Exception as exc:            # reported in the result, not raised here
                self.error = str(exc)
        self._thread = threading.Thread(target=run, daemon=True)
        self._thread.start()

    def _on_feedback(self, progress: float, error_mm: float) -> None:
        if self.accepted_at is None:            # the first feedback: the goal runs
            self.accepted_at = self._count()

    def close(self, timeout_s: float = 5.0) -> None:
        """Wait for the goal's thread (at most ``timeout_s``), then stop serving."""
        if self._thread is not None:
            self._thread.join(timeout=timeout_s)
        self._executor.shutdown()
        self._spinner.join(timeout=timeout_s)
        self._node.destroy_node()


def goal_summary(step: np.ndarray, first: int, last: int, run: GoalRun) -> dict:
    """
    Return the step with the built-in path (before the goal) and with the goal active [ms].

    ``step`` (n,) [ms] holds the measured periods, metrics counts ``first`` to ``last``.
    """
    out = {'result': run.result, 'error': run.error}
    if run.sent_at is None or run.accepted_at is None:
        return {**out, 'path_step': stats(step), 'goal_step': stats(np.array([]))}
    sent, begun = run.sent_at - first, run.accepted_at - first
    ended = (last if run.ended_at is None else min(run.ended_at, last)) - first
    out.update(path_step=stats(step[:max(sent, 0)]), goal_step=stats(step[begun:ended]),
               path_periods=int(max(sent, 0)), goal_periods=int(max(ended - begun, 0)))
    out['goal_over_path_step'] = out['goal_step']['median'] / max(
        out['path_step']['median'], 1e-9)
    return out


__all__ = ['circle_goal', 'CIRCLE_POINTS', 'CIRCLE_RADIUS_M', 'goal_summary', 'GoalRun']
