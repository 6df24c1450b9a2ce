"""
controller_node and mock_baxter with real rclpy, in this process.

Each test has its own rclpy context and a single-threaded executor spun in bounded
``spin_once`` loops; a probe node plays Baxter (publishes joint states) and listens to
the commands, diagnostics and metrics.
"""

import time

from baxter_constrained_ctrl.nodes.controller_node import StartupError
from baxter_constrained_ctrl.nodes.mock_baxter import MockBaxter
from baxter_constrained_ctrl.runtime.mock_arm import BAXTER_JOINTS
from helpers import THETA0
import numpy as np
import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger


def test_shuffled_full_baxter_joint_state_is_matched_by_name(ros):
    make, probe, *_ = ros
    # body anchor: the command keeps n.v_C = 0 exactly at the state it was computed for
    # (with the world anchor it is -k_c g, the feedback of section 9)
    node = make(controller='closed_form', constraint_anchor='body')
    probe.spin(1.0, probe.publish)
    assert node.loop.mode == 'tracking'
    np.testing.assert_allclose(node.loop.gate.latest.q, THETA0)
    moving = [c for _, c in probe.commands if np.abs(c).max() > 0]
    assert moving, 'the controller never commanded a motion'
    assert all(c.size == 7 and np.all(np.isfinite(c)) for _, c in probe.commands)
    assert probe.metrics and probe.metrics[-1]['constraint_velocity_mm_s'] < 1e-9


def test_bad_parameter_at_run_time_is_refused_and_the_old_value_kept(ros):
    make, probe, *_ = ros
    node = make()
    for name, value in (('alpha', 1.5), ('kp', -2.0), ('controller', 'pid'),
                        ('controller', 'sqp'), ('rate_hz', 50.0), ('delta', 0.0)):
        result = node.set_parameters([Parameter(name, value=value)])[0]
        assert not result.successful, (name, value)
        assert result.reason
    assert node.get_parameter('alpha').value == 0.5
    assert node.loop.config.alpha == 0.5
    assert node.set_parameters([Parameter('alpha', value=0.9)])[0].successful
    assert node.loop.config.alpha == 0.9 and node.loop.controller.gains.alpha == 0.9
    assert node.set_parameters([Parameter('controller', value='closed_form')])[0].successful
    assert node.loop.controller_name == 'closed_form'


def test_parameter_change_over_the_ros_service(ros):
    make, probe, context, executor = ros
    make()
    client = probe.node.create_client(SetParameters, '/controller_node/set_parameters')
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(SetParameters.Request(
        parameters=[Parameter('alpha', value=2.0).to_parameter_msg()]))
    executor.spin_until_future_complete(future, timeout_sec=5.0)
    assert not future.result().results[0].successful
    assert 'alpha' in future.result().results[0].reason


@pytest.mark.parametrize('overrides, message', [
    ({'alpha': 1.5}, 'alpha'),
    ({'controller': 'pid'}, 'controller must be one of'),
    ({'constraint_normals': [0.0, 0.0, 0.0]}, 'zero length'),
    ({'kp': 0.0}, 'kp must be > 0'),
])
def test_bad_parameter_at_start_up_refuses_to_start(ros, overrides, message):
    make, *_ = ros
    with pytest.raises(StartupError, match=message):
        make(**overrides)


def test_start_and_stop_services(ros):
    make, probe, context, executor = ros
    node = make(autostart=False)
    probe.spin(0.3, probe.publish)
    assert node.loop.mode == 'idle'
    assert all(np.all(c == 0) for _, c in probe.commands)
    start = probe.node.create_client(Trigger, '/controller_node/start')
    stop = probe.node.create_client(Trigger, '/controller_node/stop')
    assert start.wait_for_service(timeout_sec=5.0) and stop.wait_for_service(timeout_sec=5.0)
    future = start.call_async(Trigger.Request())
    probe.spin(0.5, probe.publish)
    assert future.result().success and node.loop.mode == 'tracking'
    assert any(np.abs(c).max() > 0 for _, c in probe.commands)
    future = stop.call_async(Trigger.Request())
    probe.spin(0.2, probe.publish)
    assert future.result().success and node.loop.mode == 'idle'
    count = len(probe.commands)
    probe.spin(0.3, probe.publish)
    assert all(np.all(c == 0) for _, c in probe.commands[count:])


def test_watchdog_zeroes_the_command_on_stale_input_and_resumes(ros):
    make, probe, *_ = ros
    node = make(controller='closed_form', joint_state_timeout=0.1)
    probe.spin(0.6, probe.publish)
    assert node.loop.mode == 'tracking'
    silence = time.monotonic()
    probe.spin(0.4)                                   # the publisher stops
    late = [c for t, c in probe.commands if t > silence + 0.1 + 0.02]
    assert late and all(np.all(c == 0) for c in late)
    assert 'stale_input' in probe.faults()
    probe.spin(0.5, probe.publish)                    # fresh states return
    assert node.loop.mode == 'tracking'
    assert any(np.abs(c).max() > 0 for t, c in probe.commands if t > silence + 0.45)


def test_zero_command_on_shutdown(ros):
    make, probe, *_ = ros
    node = make(controller='closed_form')
    probe.spin(0.5, probe.publish)
    node.destroy_timer(node.timer)                    # the periods end, as main()'s spin
    probe.spin(0.1, probe.publish)                    # (fresh states: no watchdog zeros)
    count = len(probe.commands)
    assert np.abs(probe.commands[-1][1]).max() > 0
    node.publish_final()                              # what main() runs before it exits
    probe.spin(0.1)
    assert len(probe.commands) == count + 1
    np.testing.assert_array_equal(probe.commands[-1][1], 0.0)


def test_mock_integrates_commands_and_stops_after_the_timeout(ros):
    _, probe, context, executor = ros
    mock = MockBaxter(context=context)
    executor.add_node(mock)
    received = []                                     # when the mock took each command
    take = mock.arm.command
    mock.arm.command = lambda theta_dot, now_s: (received.append(now_s),
                                                 take(theta_dot, now_s))
    states = []
    probe.node.create_subscription(JointState, '/robot/joint_states',
                                   lambda m: states.append(m), 100)
    pub = probe.node.create_publisher(Float64MultiArray,
                                      '/right_arm_velocity_controller/commands', 10)
    command = [0.1, 0, 0, 0, 0, 0, 5.0]               # w2 over its 4 rad/s limit
    probe.spin(0.5, lambda: pub.publish(Float64MultiArray(data=command)))
    probe.spin(0.5)                                   # no more commands
    mock.destroy_node()
    assert set(states[-1].name) == set(BAXTER_JOINTS)
    assert len(received) > 10 and mock.arm.clock_s > received[-1] + 0.2
    # it moved from the first command it took until 0.2 s after the last one (its own
    # clock, 1 ms steps), at 0.1 rad/s on s0 and at w2's 4 rad/s limit, then held
    moving_s = received[-1] + 0.2 - received[0]
    q = dict(zip(states[-1].name, states[-1].position))
    assert q['right_s0'] == pytest.approx(THETA0[0] + 0.1 * moving_s, abs=0.1 * 2e-3)
    assert q['right_w2'] == pytest.approx(THETA0[6] + 4.0 * moving_s, abs=4.0 * 2e-3)
    v = dict(zip(states[-1].name, states[-1].velocity))
    assert v['right_s0'] == v['right_w2'] == 0.0      # stopped after 0.2 s without command
    assert mock.arm.timeouts == 1


def test_dynamic_mock_publishes_every_joint_with_velocity_and_effort(ros):
    _, probe, context, executor = ros
    mock = MockBaxter(context=context, parameter_overrides=[
        Parameter('plant', value='dynamic'), Parameter('publish_rate_hz', value=100.0),
        Parameter('jitter', value=0.002)])
    executor.add_node(mock)
    states = []
    probe.node.create_subscription(JointState, '/robot/joint_states',
                                   lambda m: states.append(m), 100)
    pub = probe.node.create_publisher(Float64MultiArray,
                                      '/right_arm_velocity_controller/commands', 10)
    command = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    command[3] = 0.2                                  # e1
    probe.spin(0.6, lambda: pub.publish(Float64MultiArray(data=command)))
    mock.destroy_node()
    assert len(states) >= 30                          # its own 100 Hz clock
    last = states[-1]
    assert set(last.name) == set(BAXTER_JOINTS)
    assert len(last.velocity) == len(last.effort) == len(last.name)
    v = dict(zip(last.name, last.velocity))
    effort = dict(zip(last.name, last.effort))
    assert v['right_e1'] == pytest.approx(0.2, rel=0.05)     # the servo has settled
    assert abs(effort['right_s1']) > 10.0             # holding the arm up against gravity
    stamps = [s.header.stamp.sec + s.header.stamp.nanosec * 1e-9 for s in states]
    assert all(b >= a for a, b in zip(stamps, stamps[1:]))   # jitter keeps the order


def test_two_controllers_on_one_arm_both_halt_and_name_the_nodes(ros):
    make, probe, *_ = ros
    first = make(controller='closed_form')
    second = make(controller='closed_form', alpha=0.1)     # the same node name, as by hand
    probe.spin(2.0, probe.publish)
    for node in (first, second):
        assert node.loop.mode == 'idle'
    assert 'other_commander' in probe.faults()
    status = [s.message for s in probe.diagnostics if 'other_commander' in s.message][-1]
    assert '/controller_node, /controller_node' in status and 'one controller per arm' in status
    late = [c for t, c in probe.commands if t > time.monotonic() - 0.5]
    assert late and all(np.all(c == 0) for c in late)


def test_constraint_anchor_changes_only_between_runs(ros):
    make, probe, context, executor = ros
    node = make(controller='closed_form')
    probe.spin(0.5, probe.publish)
    assert node.loop.mode == 'tracking'
    refused = node.set_parameters([Parameter('constraint_anchor', value='body')])[0]
    assert not refused.successful and 'changes only between runs' in refused.reason
    assert node.loop.config.constraint_anchor == 'world'
    node.loop.stop()
    accepted = node.set_parameters([Parameter('constraint_anchor', value='body')])[0]
    assert accepted.successful and node.loop.config.constraint_anchor == 'body'
    assert node.loop.start(time.monotonic()) == '' and node.loop.anchor is None
