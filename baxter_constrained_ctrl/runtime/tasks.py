"""
What a run follows and how each task ends: the built-in path, goals, streamed inputs.

`Tasks` owns the run's `TaskPath` and its source (the built-in trajectory, a goal, the
servo stream, or a hold of the last point). Every switch between them is explicit: a new
goal, a streamed input or ``~/start`` ends a running goal as ``ABORTED`` and says by
what; a goal that is canceled, or aborted on a tolerance, first brings the desired point
to rest along its path within ``stop_time`` (`StopAlong`) and reports when it is there.
Per period `observe` gathers the goal's statistics from the measured pose and decides
its end: ``SUCCESSFUL`` once ``|e|`` is within the goal tolerance after the path's end,
``GOAL_TOLERANCE_VIOLATED`` if that takes longer than the goal time tolerance,
``PATH_TOLERANCE_VIOLATED`` / ``CONSTRAINT_VIOLATED`` when ``|e|`` / ``max |g|`` leaves
its tolerance on the way. Times are on the run's task clock [s] (it stops while paused).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
import math

import numpy as np

from ..task import (GoalCode, GoalResult, GoalStatistics, servo_to_position,
                    servo_to_velocity, ServoLimits, StopAlong, TaskPath, ToolPathGoal)
from ..task.goal import tolerance


class Source(StrEnum):
    """What the desired point follows."""

    PATH = 'path'                      # the built-in trajectory (figure-8, hold, waypoints)
    GOAL = 'goal'                      # a FollowToolPath goal
    SERVO = 'servo'                    # streamed targets and velocities
    HOLD = 'hold'                      # the last point of a goal, held until the next task


@dataclass
class ActiveGoal:
    """A goal being followed: its times on the task clock [s], tolerances, statistics."""

    goal_id: object
    start_s: float
    end_s: float                       # the path's end
    path_tolerance_m: float
    goal_tolerance_m: float
    goal_time_tolerance_s: float
    statistics: GoalStatistics = field(default_factory=GoalStatistics)
    ending: tuple[GoalCode, str] | None = None   # the result once the stop is at rest
    rest_s: float = math.inf           # when the stop is at rest

    def progress(self, t: float) -> float:
        """Return how far along its path the goal is (0..1)."""
        span = self.end_s - self.start_s
        return 1.0 if span <= 0.0 else min(max((t - self.start_s) / span, 0.0), 1.0)


class Tasks:
    """The run's path and source, the active goal, and the results not yet collected."""

    def __init__(self) -> None:
        self.path: TaskPath | None = None
        self.source: Source | None = None
        self.goal: ActiveGoal | None = None
        self.finished: list[GoalResult] = []
        self.switches: list[str] = []  # what replaced what, for the log (taken by the node)
        self._last_now: float | None = None    # the clock [s] of the last period seen
        self._last_input_s = -math.inf
        self._servo_moving = False     # a target stream that the time-out would stop
        self._interval: float | None = None    # the velocity stream's interval [s]

    # --- beginnings ------------------------------------------------------------------
    def begin_run(self, path: TaskPath, source: Source) -> None:
        """Follow ``path`` from the start of a run (tracking from idle), as ``source``."""
        self.path, self.source, self._last_now = path, source, None
        self._servo_moving = False

    def follow(self, goal_id, goal: ToolPathGoal, t: float, config) -> None:
        """Begin ``goal`` at task time ``t`` from the desired point there (checked before)."""
        self._replace(f'goal {str(goal_id)[:8]}')
        piece = self.path.switch(t, lambda state, _: goal.tool_path(state))
        self.goal = ActiveGoal(
            goal_id, t, t + piece.duration_s,
            tolerance(goal.path_tolerance_m, config.path_tolerance),
            tolerance(goal.goal_tolerance_m, config.goal_tolerance),
            goal.goal_time_tolerance_s or config.goal_time_tolerance)
        self.source = Source.GOAL

    def servo(self, t: float, now_s: float, config, *, target_m: np.ndarray | None = None,
              velocity_m_s: np.ndarray | None = None) -> None:
        """
        Follow a streamed ``target_m`` [m] or ``velocity_m_s`` [m/s] from task time ``t``.

        While servoing (`start_servo`, or a run begun as servo).
        """
        limits = servo_limits(config)
        if target_m is not None:
            self.path.switch(t, lambda s, a: servo_to_position(s, a, target_m, limits))
            self._last_input_s, self._servo_moving = now_s, True
            return
        # a velocity holds until the next is due (three of the stream's intervals, at most
        # servo_timeout), then comes to rest unless renewed: the tool moves by what the
        # stream asked for, not by a time-out's worth more
        interval = now_s - self._last_input_s
        if self._servo_moving or interval > config.servo_timeout:
            interval = config.servo_timeout / 3.0
        self._interval = interval if self._interval is None else \
            0.8 * self._interval + 0.2 * interval
        window = min(config.servo_timeout, 3.0 * self._interval)
        self.path.switch(t, lambda s, a: servo_to_velocity(s, a, velocity_m_s, limits))
        self.path.switch(t + window, lambda s, a: servo_to_velocity(s, a, np.zeros(3), limits))
        self._last_input_s, self._servo_moving = now_s, False

    def start_servo(self, t: float, config) -> None:
        """Servo from task time ``t``: the desired point comes to rest and waits for input."""
        if self.source is Source.SERVO:
            return
        self._replace('servoing')
        self._stop(t, config.stop_time)
        self.source, self._servo_moving = Source.SERVO, False

    def preempt_with_path(self, t: float, config, path_from) -> None:
        """
        Replace the task by the built-in path (``~/start``): to rest, then the path.

        ``path_from(p)`` is the built-in trajectory relative to the rest point ``p`` [m];
        it ends the run at its end, as a run that begins with it does.
        """
        self._replace('the built-in trajectory (~/start)')
        self._stop(t, config.stop_time)
        self.path.switch(t + config.stop_time, lambda s, a: path_from(s.position_m),
                         ends_run=True)
        self.source = Source.PATH

    # --- endings ---------------------------------------------------------------------
    def cancel(self, goal_id, t: float, config) -> bool:
        """Begin the stop of ``goal_id`` (canceled); False if it is not the active goal."""
        goal = self.goal
        if goal is None or goal.goal_id != goal_id:
            return False
        if goal.ending is None:
            self._stop_goal(t, config, GoalCode.STOPPED, 'canceled')
        return True

    def halted(self, why: str) -> None:
        """End the tasks of a run that stopped (a halt, ~/stop, the robot): a goal as STOPPED."""
        self._finish(GoalCode.STOPPED, why)
        self.source = None
        self._servo_moving = False

    def observe(self, t: float, now_s: float, error_m: float, constraint_error_m: float,
                w_M: float, w_C: float, fallback: bool, config, stamp_ns: int = -1) -> None:
        """
        Gather one tracking period of the measured pose; end or stop tasks that are due.

        ``stamp_ns``: the header stamp of the joint state measured (a bag finds it again).
        """
        # dt on the node's clock: a pause (the arm at rest) counts, as in a bag's stamps
        dt = config.dt_s if self._last_now is None else max(now_s - self._last_now, 0.0)
        self._last_now = now_s
        if self.source is Source.SERVO and self._servo_moving and \
                now_s - self._last_input_s > config.servo_timeout:
            limits = servo_limits(config)     # the stream stopped: to rest, and hold
            self.path.switch(t, lambda s, a: servo_to_velocity(s, a, np.zeros(3), limits))
            self._servo_moving = False
        goal = self.goal
        if goal is None:
            return
        goal.statistics.add(error_m, constraint_error_m, w_M, w_C, dt, fallback, stamp_ns)
        if goal.ending is not None:
            if t >= goal.rest_s:
                self._finish(*goal.ending)
        elif t < goal.end_s:
            if error_m > goal.path_tolerance_m:
                self._stop_goal(t, config, GoalCode.PATH_TOLERANCE_VIOLATED, (
                    f'|e| {error_m * 1e3:.2f} mm beyond the path tolerance '
                    f'{goal.path_tolerance_m * 1e3:g} mm at {t - goal.start_s:.2f} s'))
            elif constraint_error_m > config.constraint_tolerance:
                self._stop_goal(t, config, GoalCode.CONSTRAINT_VIOLATED, (
                    f'constraint error {constraint_error_m * 1e3:.3f} mm beyond '
                    f'constraint_tolerance {config.constraint_tolerance * 1e3:g} mm at '
                    f'{t - goal.start_s:.2f} s'))
        elif error_m <= goal.goal_tolerance_m:
            self._finish(GoalCode.SUCCESSFUL, f'reached within {error_m * 1e3:.3f} mm')
        elif t > goal.end_s + goal.goal_time_tolerance_s:
            self._finish(GoalCode.GOAL_TOLERANCE_VIOLATED, (
                f'|e| {error_m * 1e3:.3f} mm beyond the goal tolerance '
                f'{goal.goal_tolerance_m * 1e3:g} mm {goal.goal_time_tolerance_s:g} s after '
                "the path's end"))

    def take_finished(self) -> list[GoalResult]:
        """Return (and forget) the goals that ended since the last call."""
        finished, self.finished = self.finished, []
        return finished

    # --- helpers ---------------------------------------------------------------------
    def _replace(self, by: str) -> None:
        """Say what the running task was replaced by; a running goal ends ABORTED."""
        goal = self.goal
        if goal is not None:
            self._finish(GoalCode.ABORTED, f'preempted by {by}')
            self.switches.append(f'goal {str(goal.goal_id)[:8]} preempted by {by}')
        elif self.source in (Source.PATH, Source.SERVO):
            self.switches.append(f'{self.source} replaced by {by}')

    def _stop(self, t: float, stop_time_s: float) -> None:
        """Bring the desired point to rest along its path from task time ``t``."""
        frozen = self.path.frozen()
        self.path.switch(t, lambda s, a: StopAlong(frozen, t, stop_time_s))

    def _stop_goal(self, t: float, config, code: GoalCode, why: str) -> None:
        self._stop(t, config.stop_time)
        self.goal.ending, self.goal.rest_s = (code, why), t + config.stop_time

    def _finish(self, code: GoalCode, why: str) -> None:
        goal = self.goal
        if goal is None:
            return
        self.finished.append(GoalResult(goal.goal_id, code, why, goal.statistics))
        self.goal = None
        self.source = Source.HOLD


def servo_limits(config) -> ServoLimits:
    """Return the servo filter's limits from the parameters."""
    return ServoLimits(config.servo_max_speed, config.servo_max_acceleration,
                       config.servo_max_jerk)


__all__ = ['ActiveGoal', 'servo_limits', 'Source', 'Tasks']
