"""
A tool-path goal: what it asks, the checks before it runs, and what it reports at its end.

`ToolPathGoal` carries a FollowToolPath goal without ROS; `check_goal_form` and
`check_goal_speed` say why one may
not run ('' if it may); `GoalStatistics` gathers, period by period, what the result
reports: the largest and root-mean-square tool error ``|e|`` [m], the largest constraint
error ``max |g|`` [m], the paper's indices ``W_M = sum w_M dt`` and ``W_C = sum w_C dt``
over the goal (``dt`` [s] between its periods on the node's clock: a pause, the arm at
rest, counts), and the QP fallbacks.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum
import math

import numpy as np

from .tool_path import ToolPath
from ..interface import BASE_FRAME
from ..trajectory import Sample

MAX_POINTS = 100_000
"""A goal with more points than this is refused (memory and check time)."""


class GoalCode(IntEnum):
    """The result's ``error_code`` (FollowToolPath.action's constants)."""

    SUCCESSFUL = 0
    INVALID_GOAL = -1
    PATH_TOLERANCE_VIOLATED = -2
    GOAL_TOLERANCE_VIOLATED = -3
    ROBOT_NOT_READY = -4
    CONSTRAINT_VIOLATED = -5
    STOPPED = -6
    ABORTED = -7


@dataclass(frozen=True)
class ToolPathGoal:
    """
    A goal's points and tolerances (SI units).

    ``times_s`` (n,) since the goal starts, ``positions_m`` and ``velocities_m_s`` (n, 3)
    in ``frame`` (a row of NaN velocities: interpolated); ``relative``: positions are
    offsets from the desired point when the goal starts. Tolerances [m]: 0 takes the
    node's parameter, < 0 means none; ``goal_time_tolerance_s`` 0 takes the parameter.
    """

    times_s: np.ndarray
    positions_m: np.ndarray
    velocities_m_s: np.ndarray
    frame: str = ''
    relative: bool = False
    path_tolerance_m: float = 0.0
    goal_tolerance_m: float = 0.0
    goal_time_tolerance_s: float = 0.0

    def absolute_positions(self, origin_m: np.ndarray) -> np.ndarray:
        """Return the points [m] in the base frame, given where the goal starts."""
        return self.positions_m + origin_m if self.relative else self.positions_m

    def tool_path(self, start: Sample) -> ToolPath:
        """Return the path from ``start`` (the desired point now) through the points."""
        return ToolPath(start, self.times_s, self.absolute_positions(start.position_m),
                        self.velocities_m_s)


def tolerance(asked: float, default: float) -> float:
    """Return the tolerance in force: ``asked`` > 0, the default for 0, inf for < 0."""
    if asked < 0.0:
        return math.inf
    return asked if asked > 0.0 else default


def check_goal_form(goal: ToolPathGoal) -> str:
    """Return why ``goal`` is malformed, or '': points, frame, values, times, tolerances."""
    times, positions, velocities = goal.times_s, goal.positions_m, goal.velocities_m_s
    n = len(times)
    if n == 0:
        return 'the goal has no points'
    if n > MAX_POINTS:
        return f'the goal has {n} points; at most {MAX_POINTS}'
    if goal.frame not in ('', BASE_FRAME):
        return (f'unknown frame {goal.frame!r}: points are given in the base frame '
                f'{BASE_FRAME!r} (or an empty frame_id)')
    if positions.shape != (n, 3) or velocities.shape != (n, 3):
        return f'{n} times but positions {positions.shape} and velocities {velocities.shape}'
    if not np.all(np.isfinite(times)) or not np.all(np.isfinite(positions)):
        bad = int(np.flatnonzero(~(np.isfinite(times) & np.isfinite(positions).all(axis=1)))[0])
        return f'point {bad} has a non-finite time or position'
    unset = np.isnan(velocities).all(axis=1)
    if not np.all(np.isfinite(velocities[~unset])):
        bad = int(np.flatnonzero(~unset & ~np.isfinite(velocities).all(axis=1))[0])
        return (f'point {bad} has a partly non-finite velocity: give all three components, '
                'or all NaN to let the node interpolate')
    if times[0] <= 0.0:
        return f'time_from_start must be > 0; point 0 has {times[0]:g} s'
    steps = np.diff(times)
    if np.any(steps <= 0.0):
        bad = int(np.flatnonzero(steps <= 0.0)[0]) + 1
        return (f'times must increase strictly: point {bad} at {times[bad]:g} s follows '
                f'{times[bad - 1]:g} s')
    if not unset[-1] and np.any(velocities[-1] != 0.0):
        return 'the last point must be reached at rest: give it zero (or NaN) velocity'
    for name in ('path_tolerance_m', 'goal_tolerance_m', 'goal_time_tolerance_s'):
        if not math.isfinite(getattr(goal, name)):
            return f'{name} is not finite'
    if goal.goal_time_tolerance_s < 0.0:
        return 'goal_time_tolerance must be >= 0'
    return ''


def check_goal_speed(goal: ToolPathGoal, start: Sample, max_tool_speed_m_s: float) -> str:
    """Return why the path of (well-formed) ``goal`` from ``start`` is too fast, or ''."""
    speed, piece = goal.tool_path(start).peak_speed()
    if speed > max_tool_speed_m_s:
        where = 'to point 0' if piece == 0 else f'between points {piece - 1} and {piece}'
        return (f'the tool would move at {speed:.3g} m/s {where} (max_tool_speed '
                f'{max_tool_speed_m_s:g} m/s)')
    return ''


@dataclass
class GoalStatistics:
    """What a goal's result reports, gathered period by period (module doc)."""

    max_error_m: float = 0.0
    max_constraint_error_m: float = 0.0
    W_M: float = 0.0
    W_C: float = 0.0
    fallbacks: int = 0
    periods: int = 0
    first_stamp_ns: int = -1           # the joint states of the first and last period
    last_stamp_ns: int = -1
    _squares: float = field(default=0.0, repr=False)

    def add(self, error_m: float, constraint_error_m: float, w_M: float, w_C: float,
            dt_s: float, fallback: bool, stamp_ns: int = -1) -> None:
        """
        Add one period: ``|e|`` [m], ``max |g|`` [m], the indices, its length ``dt`` [s].

        ``stamp_ns``: the header stamp of the joint state the period measured.
        """
        if self.periods == 0:
            self.first_stamp_ns = stamp_ns
        self.last_stamp_ns = stamp_ns
        self.periods += 1
        self.max_error_m = max(self.max_error_m, error_m)
        self._squares += error_m * error_m
        self.max_constraint_error_m = max(self.max_constraint_error_m, constraint_error_m)
        self.W_M += w_M * dt_s
        self.W_C += w_C * dt_s
        self.fallbacks += int(fallback)

    @property
    def rms_error_m(self) -> float:
        """Return the root mean square of ``|e|`` over the periods [m]."""
        return math.sqrt(self._squares / self.periods) if self.periods else 0.0


@dataclass(frozen=True)
class GoalResult:
    """How a goal ended: its code, why, and its statistics."""

    goal_id: object
    code: GoalCode
    message: str
    statistics: GoalStatistics


__all__ = ['check_goal_form', 'check_goal_speed', 'GoalCode', 'GoalResult',
           'GoalStatistics', 'MAX_POINTS', 'tolerance', 'ToolPathGoal']
