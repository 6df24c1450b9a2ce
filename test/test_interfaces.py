"""
baxter_constrained_ctrl_msgs: the FollowToolPath action and its ToolPathPoint.

In the venv the package is built by tools/build_interfaces.sh (``make test`` runs it
first); in a Jazzy workspace colcon builds it beside this package. The fields, the result
codes and one goal → feedback → result exchange over rclpy's action layer.
"""

import math
import time

from action_msgs.msg import GoalStatus
from baxter_constrained_ctrl.interface import BASE_FRAME, FOLLOW_TOOL_PATH_ACTION
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point, Vector3
import pytest
import rclpy
from rclpy.action import ActionClient, ActionServer
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

NOT_BUILT = ('baxter_constrained_ctrl_msgs is not built: run tools/build_interfaces.sh '
             '(make test does) or build it in the workspace')
FollowToolPath = pytest.importorskip('baxter_constrained_ctrl_msgs.action',
                                     reason=NOT_BUILT).FollowToolPath
ToolPathPoint = pytest.importorskip('baxter_constrained_ctrl_msgs.msg',
                                    reason=NOT_BUILT).ToolPathPoint


def test_tool_path_point_fields():
    assert ToolPathPoint.get_fields_and_field_types() == {
        'position': 'geometry_msgs/Point',
        'velocity': 'geometry_msgs/Vector3',
        'time_from_start': 'builtin_interfaces/Duration',
    }


def test_follow_tool_path_fields():
    assert FollowToolPath.Goal.get_fields_and_field_types() == {
        'header': 'std_msgs/Header',
        'relative': 'boolean',
        'points': 'sequence<baxter_constrained_ctrl_msgs/ToolPathPoint>',
        'path_tolerance': 'double',
        'goal_tolerance': 'double',
        'goal_time_tolerance': 'builtin_interfaces/Duration',
    }
    assert FollowToolPath.Result.get_fields_and_field_types() == {
        'error_code': 'int32',
        'error_string': 'string',
        'max_error': 'double',
        'rms_error': 'double',
        'max_constraint_error': 'double',
        'w_m': 'double',
        'w_c': 'double',
        'fallbacks': 'uint32',
    }
    assert FollowToolPath.Feedback.get_fields_and_field_types() == {
        'time_from_start': 'builtin_interfaces/Duration',
        'desired': 'geometry_msgs/Point',
        'actual': 'geometry_msgs/Point',
        'error': 'geometry_msgs/Vector3',
        'constraint_error': 'double',
        'w_m_now': 'double',
        'w_c_now': 'double',
        'progress': 'double',
    }


def test_follow_tool_path_error_codes():
    result = FollowToolPath.Result
    assert (result.SUCCESSFUL, result.INVALID_GOAL, result.PATH_TOLERANCE_VIOLATED,
            result.GOAL_TOLERANCE_VIOLATED, result.ROBOT_NOT_READY,
            result.CONSTRAINT_VIOLATED, result.STOPPED, result.ABORTED) == (
        0, -1, -2, -3, -4, -5, -6, -7)


@pytest.fixture
def ros():
    """Give a context of its own and one executor; shut both down afterwards."""
    context = Context()
    rclpy.init(context=context, args=[])
    executor = SingleThreadedExecutor(context=context)
    yield context, executor
    executor.shutdown()
    rclpy.try_shutdown(context=context)


def spin_until(executor, done, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while not done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return done()


def test_goal_feedback_result_exchange(ros):
    context, executor = ros
    server_node = rclpy.create_node('follow_tool_path_server', context=context)
    client_node = rclpy.create_node('follow_tool_path_client', context=context)
    received = []

    def execute(goal_handle):
        received.append(goal_handle.request)
        feedback = FollowToolPath.Feedback(
            time_from_start=Duration(sec=0, nanosec=500_000_000),
            desired=Point(x=0.6, y=-0.2, z=0.3), actual=Point(x=0.6, y=-0.2, z=0.299),
            error=Vector3(z=0.001), constraint_error=2e-5, w_m_now=0.15, w_c_now=250.0,
            progress=0.5)
        goal_handle.publish_feedback(feedback)
        goal_handle.succeed()
        return FollowToolPath.Result(
            error_code=FollowToolPath.Result.SUCCESSFUL, max_error=0.001, rms_error=4e-4,
            max_constraint_error=2e-5, w_m=0.1515, w_c=249.7, fallbacks=3)

    server = ActionServer(server_node, FollowToolPath, FOLLOW_TOOL_PATH_ACTION, execute)
    client = ActionClient(client_node, FollowToolPath,
                          f'/follow_tool_path_server/{FOLLOW_TOOL_PATH_ACTION[2:]}')
    executor.add_node(server_node)
    executor.add_node(client_node)
    try:
        assert spin_until(executor, client.server_is_ready), 'no action server seen'
        nan = math.nan
        goal = FollowToolPath.Goal(
            relative=True, path_tolerance=0.0, goal_tolerance=-1.0,
            goal_time_tolerance=Duration(sec=1),
            points=[ToolPathPoint(position=Point(x=0.0, y=0.0, z=0.0),
                                  velocity=Vector3(x=nan, y=nan, z=nan),
                                  time_from_start=Duration(sec=0)),
                    ToolPathPoint(position=Point(x=0.05, y=0.0, z=-0.02),
                                  velocity=Vector3(x=0.0, y=0.0, z=0.0),
                                  time_from_start=Duration(sec=2))])
        goal.header.frame_id = BASE_FRAME
        feedback = []
        sent = client.send_goal_async(goal, feedback_callback=lambda m: feedback.append(m))
        assert spin_until(executor, sent.done), 'the goal was not answered'
        goal_handle = sent.result()
        assert goal_handle.accepted
        result_future = goal_handle.get_result_async()
        assert spin_until(executor, lambda: result_future.done() and feedback), 'no result'

        request, = received
        assert request.header.frame_id == BASE_FRAME and request.relative
        assert request.goal_tolerance == -1.0 and request.goal_time_tolerance.sec == 1
        assert len(request.points) == 2
        assert all(math.isnan(v) for v in (request.points[0].velocity.x,
                                           request.points[0].velocity.y,
                                           request.points[0].velocity.z))
        assert request.points[1].position.x == 0.05
        assert request.points[1].time_from_start.sec == 2

        message, = feedback
        assert message.feedback.progress == 0.5
        assert message.feedback.actual.z == pytest.approx(0.299)
        assert message.feedback.w_c_now == 250.0

        response = result_future.result()
        assert response.status == GoalStatus.STATUS_SUCCEEDED
        assert response.result.error_code == FollowToolPath.Result.SUCCESSFUL
        assert (response.result.w_m, response.result.w_c) == (0.1515, 249.7)
        assert response.result.fallbacks == 3
    finally:
        client.destroy()
        server.destroy()
        client_node.destroy_node()
        server_node.destroy_node()
