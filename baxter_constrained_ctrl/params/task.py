"""
The parameters of the tasks given at run time: FollowToolPath goals and streamed inputs.

Part of `CONTROLLER_PARAMETERS`; the node reads them when a goal or a streamed input
arrives, so a change acts on the next one.
"""

from __future__ import annotations

from .schema import ParameterSpec

_S = ParameterSpec
TASK_PARAMETERS: tuple[ParameterSpec, ...] = (
    _S('max_tool_speed', 0.1, 'a goal whose path would move the tool faster than this '
       'anywhere is refused [m/s]', lo=0.0, hi=2.0, positive=True, dynamic=True),
    _S('stop_time', 0.5, 'a canceled or aborted goal, ~/stop of servoing or a preemption '
       'by ~/start brings the desired point to rest along its path within this long [s]',
       lo=0.0, hi=10.0, positive=True, dynamic=True),
    _S('goal_time_tolerance', 1.0, "a goal's default time after its path's end to come "
       'within its goal tolerance, else GOAL_TOLERANCE_VIOLATED [s]', lo=0.0, hi=60.0,
       positive=True, dynamic=True),
    _S('feedback_rate_hz', 10.0, 'FollowToolPath feedback rate, published between periods '
       '[Hz]', lo=0.0, hi=100.0, positive=True),
    _S('servo_max_speed', 0.05, 'streamed inputs: the desired point never moves faster '
       'than this (2-norm) [m/s]', lo=0.0, hi=1.0, positive=True, dynamic=True),
    _S('servo_max_acceleration', 0.25, 'streamed inputs: acceleration limit (2-norm) '
       '[m/s^2]', lo=0.0, hi=10.0, positive=True, dynamic=True),
    _S('servo_max_jerk', 1.0, 'streamed inputs: jerk limit (2-norm) [m/s^3] (doc/tasks.md: an '
       'arm whose servos lag)', lo=0.0, hi=100.0, positive=True, dynamic=True),
    _S('servo_timeout', 0.2, 'streamed inputs: with none for this long the desired point '
       'comes to rest (within the limits above) and holds [s]', lo=0.0, hi=10.0,
       positive=True, dynamic=True),
    _S('servo_autostart', False, 'a streamed input starts servoing by itself (from idle, '
       'or preempting a goal); false: call ~/start_servo first', dynamic=True),
)

__all__ = ['TASK_PARAMETERS']
