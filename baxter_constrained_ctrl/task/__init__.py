"""
Tasks given at run time: tool paths (goals), streamed targets, stops, and their switches.

Every piece is a `Trajectory` (``sample(t) -> (p_d, p_d')``); `TaskPath` strings them
together on a run's task clock, each new piece starting from the position and velocity
the one before had at the switch, so that a switch never jumps.
"""

from .goal import (check_goal_form, check_goal_speed, GoalCode, GoalResult,
                   GoalStatistics, ToolPathGoal)
from .servo import servo_to_position, servo_to_velocity, ServoLimits
from .task_path import StopAlong, TaskPath
from .tool_path import ToolPath

__all__ = ['check_goal_form', 'check_goal_speed', 'GoalCode', 'GoalResult',
           'GoalStatistics', 'servo_to_position', 'servo_to_velocity', 'ServoLimits',
           'StopAlong', 'TaskPath', 'ToolPath', 'ToolPathGoal']
