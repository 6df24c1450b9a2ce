"""
FollowToolPath messages and the package's ROS-free goal and result, both ways (SI units).

The action server (`task_server`) reads goals and writes results with them; a client
(`send_path`, the tests) writes goals.
"""

from __future__ import annotations

import math

from baxter_constrained_ctrl_msgs.action import FollowToolPath
from baxter_constrained_ctrl_msgs.msg import ToolPathPoint
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point, Vector3
import numpy as np

from ..task import GoalResult, ToolPathGoal


def duration_s(duration: Duration) -> float:
    """Convert a builtin_interfaces/Duration to seconds."""
    return duration.sec + duration.nanosec * 1e-9


def seconds_to_duration(seconds: float) -> Duration:
    """Convert seconds (finite, >= 0) to a builtin_interfaces/Duration."""
    whole = math.floor(seconds)
    return Duration(sec=int(whole), nanosec=min(int(round((seconds - whole) * 1e9)), 999_999_999))


def goal_from_msg(request) -> ToolPathGoal:
    """Return the ROS-free goal of a FollowToolPath goal message (SI units)."""
    points = request.points
    return ToolPathGoal(
        times_s=np.array([duration_s(p.time_from_start) for p in points], dtype=float),
        positions_m=np.array([(p.position.x, p.position.y, p.position.z) for p in points],
                             dtype=float).reshape(-1, 3),
        velocities_m_s=np.array([(p.velocity.x, p.velocity.y, p.velocity.z) for p in points],
                                dtype=float).reshape(-1, 3),
        frame=request.header.frame_id, relative=request.relative,
        path_tolerance_m=request.path_tolerance, goal_tolerance_m=request.goal_tolerance,
        goal_time_tolerance_s=duration_s(request.goal_time_tolerance))


def result_msg(result: GoalResult) -> FollowToolPath.Result:
    """Return the action's result message of ``result``."""
    s = result.statistics
    return FollowToolPath.Result(
        error_code=int(result.code), error_string=result.message,
        max_error=s.max_error_m, rms_error=s.rms_error_m,
        max_constraint_error=s.max_constraint_error_m, w_m=s.W_M, w_c=s.W_C,
        fallbacks=s.fallbacks)


def goal_msg(goal: ToolPathGoal):
    """Return the FollowToolPath goal message of ``goal``."""
    points = [ToolPathPoint(position=Point(x=p[0], y=p[1], z=p[2]),
                            velocity=Vector3(x=v[0], y=v[1], z=v[2]),
                            time_from_start=seconds_to_duration(t))
              for t, p, v in zip(goal.times_s.tolist(), goal.positions_m.tolist(),
                                 goal.velocities_m_s.tolist())]
    msg = FollowToolPath.Goal(relative=goal.relative, points=points,
                              path_tolerance=goal.path_tolerance_m,
                              goal_tolerance=goal.goal_tolerance_m,
                              goal_time_tolerance=seconds_to_duration(goal.goal_time_tolerance_s))
    msg.header.frame_id = goal.frame
    return msg


__all__ = ['duration_s', 'goal_from_msg', 'goal_msg', 'result_msg', 'seconds_to_duration']
