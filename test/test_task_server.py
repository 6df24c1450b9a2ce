"""
The controller node's task interfaces over DDS: FollowToolPath goals and streamed inputs.

A controller node and the probe's kinematic arm (``ros`` fixture) in one process; the
goals are sent by an rclpy ActionClient and judged from the arm's positions
(`Probe.arm_q`), the commands and the results.
"""

import time

from baxter_constrained_ctrl.factory import build_constrained_arm
from baxter_constrained_ctrl.nodes.goal_messages import seconds_to_duration
from baxter_constrained_ctrl.params import load_config
from baxter_constrained_ctrl_msgs.action import FollowToolPath
from baxter_constrained_ctrl_msgs.msg import ToolPathPoint
from geometry_msgs.msg import Point, PointStamped, TwistStamped, Vector3
import numpy as np
import pytest
from rclpy.action import ActionClient
from std_srvs.srv import Trigger

ACTION = '/controller_node/follow_tool_path'
NAN = float('nan')
SYSTEM = build_constrained_arm(load_config(None, {}))


def tool(q):
    """Return the tool position [m] at the joint angles ``q``."""
    return SYSTEM.evaluate(np.asarray(q), False).tool_position_m


def point(t, x, y, z, v=(NAN, NAN, NAN)):
    return ToolPathPoint(position=Point(x=float(x), y=float(y), z=float(z)),
                         velocity=Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2])),
                         time_from_start=seconds_to_duration(t))


def goal(points, relative=True, frame='', **tolerances):
    msg = FollowToolPath.Goal(relative=relative, points=points, **tolerances)
    msg.header.frame_id = frame
    return msg


SQUARE = [point(1, 0, -0.01, 0), point(2, 0, -0.01, 0.01), point(3, 0, 0, 0.01),
          point(4, 0, 0, 0)]


class Client:
    """An ActionClient on the probe's node, with the feedback it heard."""

    def __init__(self, probe):
        self.probe = probe
        self.client = ActionClient(probe.node, FollowToolPath, ACTION)
        assert self.client.wait_for_server(timeout_sec=10.0)
        self.feedback = []

    def send(self, msg):
        """Send ``msg``; return the goal handle once answered (accepted or not)."""
        future = self.client.send_goal_async(msg, feedback_callback=lambda f: self.feedback
                                             .append(f.feedback))
        self.probe.spin_until(future.done, 10.0, 'the goal answer', self.probe.publish)
        return future.result()

    def result(self, handle, timeout=30.0):
        future = handle.get_result_async()
        self.probe.spin_until(future.done, timeout, 'the result', self.probe.publish)
        return future.result().result


@pytest.fixture
def tracked(ros):
    """Yield a controller on the probe's arm, idle until a task comes, and a client."""
    make, probe, *_ = ros
    node = make(autostart=False, controller='closed_form')
    probe.spin_until(lambda: node.loop.gate.latest is not None, 10.0, 'a joint state',
                     probe.publish)
    client = Client(probe)
    yield node, probe, client
    client.client.destroy()


def test_a_square_goal_succeeds_and_its_result_matches_the_arm(tracked):
    node, probe, client = tracked
    start = tool(probe.arm_q())
    handle = client.send(goal(SQUARE))
    assert handle.accepted
    result = client.result(handle)
    assert result.error_code == FollowToolPath.Result.SUCCESSFUL, result.error_string
    reached = tool(probe.arm_q())
    assert np.linalg.norm(reached - start) < 2e-4          # the square closes where it began
    assert 0 < result.max_error < 1.5e-3 and result.rms_error <= result.max_error
    assert result.w_m > 0 and result.w_c > 0
    assert client.feedback and 0.0 <= client.feedback[-1].progress <= 1.0
    assert node.loop.mode == 'done'


@pytest.mark.parametrize('points, frame, reason', [
    ([], '', 'no points'),
    ([point(2, 0, 0, 0.01), point(1, 0, 0, 0.02)], '', 'times must increase'),
    ([point(1, 0, NAN, 0)], '', 'non-finite'),
    ([point(0.1, 0, 0, 0.2)], '', 'max_tool_speed'),
    ([point(1, 0, 0, 0.01)], 'world', 'unknown frame'),
])
def test_each_invalid_goal_is_rejected_with_its_reason_and_nothing_moves(
        tracked, points, frame, reason):
    node, probe, client = tracked
    handle = client.send(goal(points, frame=frame))
    assert not handle.accepted
    assert reason in node.tasks.refused, node.tasks.refused
    probe.spin(0.2, probe.publish)
    assert not probe.moving_since(0) and node.loop.mode == 'idle'


def test_a_goal_is_rejected_while_the_robot_is_not_ready(tracked):
    node, probe, client = tracked
    node.loop.set_robot_ready(False, 'e-stop pressed')
    handle = client.send(goal(SQUARE))
    assert not handle.accepted and 'e-stop pressed' in node.tasks.refused


def test_cancel_brings_the_tool_to_rest_within_stop_time_and_holds(tracked):
    node, probe, client = tracked
    handle = client.send(goal([point(4, 0, -0.04, 0)]))
    probe.spin(1.5, probe.publish)
    future = handle.cancel_goal_async()
    probe.spin_until(future.done, 10.0, 'the cancel answer', probe.publish)
    canceled = time.monotonic()
    result = client.result(handle)
    assert result.error_code == FollowToolPath.Result.STOPPED and 'canceled' in result.error_string
    assert result.max_error > 0
    stop_time = node.loop.config.stop_time
    at_rest = canceled + stop_time + 2 * node.period_s + 0.05
    probe.spin_until(lambda: time.monotonic() > at_rest, 5.0, 'the stop', probe.publish)
    p0 = tool(probe.arm_q())
    probe.spin(0.3, probe.publish)
    assert np.linalg.norm(tool(probe.arm_q()) - p0) < 1e-4            # held
    assert node.loop.mode == 'done'


def test_a_second_goal_preempts_the_first_without_a_jump(tracked):
    node, probe, client = tracked
    first = client.send(goal([point(4, 0, -0.04, 0)]))
    probe.spin(1.0, probe.publish)
    second = client.send(goal([point(2, 0, 0, 0.01)]))
    assert second.accepted
    result = client.result(first)
    assert result.error_code == FollowToolPath.Result.ABORTED
    assert 'preempted' in result.error_string
    assert client.result(second).error_code == FollowToolPath.Result.SUCCESSFUL
    commands = np.array([c for _, c in probe.commands])
    bound = node.loop.config.max_joint_acceleration * node.period_s
    assert np.abs(np.diff(commands, axis=0)).max() <= bound + 1e-9


def test_a_streamed_target_is_reached_and_the_tool_never_exceeds_the_servo_speed(tracked):
    node, probe, client = tracked
    start_servo = probe.node.create_client(Trigger, '/controller_node/start_servo')
    assert start_servo.wait_for_service(timeout_sec=10.0)
    future = start_servo.call_async(Trigger.Request())
    probe.spin_until(future.done, 10.0, 'the answer of ~/start_servo', probe.publish)
    assert future.result().success, future.result().message
    target_pub = probe.node.create_publisher(PointStamped, '/controller_node/tool_target', 10)
    start = tool(probe.arm_q())
    target = start + [0.0, -0.05, 0.0]
    msg = PointStamped()
    msg.point.x, msg.point.y, msg.point.z = target.tolist()
    positions = []

    def stream():
        probe.publish()
        target_pub.publish(msg)
        positions.append((time.monotonic(), tool(probe.arm_q())))
    probe.spin_until(lambda: np.linalg.norm(tool(probe.arm_q()) - target) < 1e-3, 10.0,
                     'the target reached', stream)
    t, p = np.array([a for a, _ in positions]), np.array([b for _, b in positions])
    speeds = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.maximum(np.diff(t), 1e-3)
    assert np.percentile(speeds, 95) <= node.loop.config.servo_max_speed * 1.1


def test_a_velocity_stream_moves_the_tool_by_its_integral(tracked):
    node, probe, client = tracked
    node.loop.update(servo_autostart=True)
    pub = probe.node.create_publisher(TwistStamped, '/controller_node/tool_velocity', 10)
    msg = TwistStamped()
    msg.twist.linear.z = 0.02
    start = tool(probe.arm_q())
    end = time.monotonic() + 2.0

    def stream():
        probe.publish()
        if time.monotonic() < end:
            pub.publish(msg)
    probe.spin_until(lambda: time.monotonic() > end + 1.0, 10.0, 'the stream and the stop',
                     stream)
    moved = tool(probe.arm_q()) - start
    assert abs(moved[2] - 0.04) < 2e-3 and np.linalg.norm(moved[:2]) < 1e-3
    # the stream stopped a second ago (> servo_timeout + the stop profile): at rest
    rest = tool(probe.arm_q())
    probe.spin(0.3, probe.publish)
    assert np.linalg.norm(tool(probe.arm_q()) - rest) < 1e-4
