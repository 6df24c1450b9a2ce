"""
mock_baxter: it integrates the commands it takes, stops without them, injects faults.

In-process tests run one `MockBaxter` on the ``ros`` fixture's executor with bounded spins
(fault injection: publishing at 100 Hz, seeded) and compare what the probe received with
what the mock published and when it sampled it; as its own process it must stop the arm
once the controller is killed, and refuse bad parameters at start-up in one line.
"""

import os
import signal
import subprocess
import sys
import time

from baxter_constrained_ctrl.nodes.mock_baxter import MockBaxter
from baxter_constrained_ctrl.runtime.mock_arm import BAXTER_JOINTS
from helpers import node_refuses, THETA0
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from ros_probe import ARM, spin_until
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

MARGIN_S = 0.03          # DDS delivery and executor scheduling on a loaded 2-core machine
JOINT_STATE_COMMANDS = '/test/joint_state_commands'


# --- commands: integrated, by name, stopped after the timeout -----------------------------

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
    probe.spin(0.5, lambda: pub.publish(Float64MultiArray(data=command)))   # the stimulus

    def holding():                                    # then no more commands
        v = dict(zip(states[-1].name, states[-1].velocity))
        return mock.arm.timeouts and v['right_s0'] == 0.0 and mock.arm.clock_s > \
            received[-1] + 0.2
    probe.spin_until(holding, 5.0, 'the mock holding after its command timeout')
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


def test_commands_take_effect_command_latency_after_they_arrive_in_order(ros):
    _, probe, context, executor = ros
    mock = MockBaxter(context=context, parameter_overrides=[
        Parameter('command_latency', value=0.05), Parameter('command_jitter', value=0.02)])
    executor.add_node(mock)
    arrived, executed = [], []
    take, execute = mock._command, mock.arm.command
    mock._command = lambda values: (arrived.append((time.monotonic(), values[0])),
                                    take(values))
    mock.arm.command = lambda theta_dot, now_s: (executed.append((now_s, theta_dot[0])),
                                                 execute(theta_dot, now_s))
    pub = probe.node.create_publisher(Float64MultiArray,
                                      '/right_arm_velocity_controller/commands', 10)
    count = [0]

    def send():
        count[0] += 1
        pub.publish(Float64MultiArray(data=[1e-3 * count[0]] + [0.0] * 6))
    probe.spin(0.3, send)
    probe.spin_until(lambda: len(executed) == len(arrived), 5.0, 'the commands in flight')
    mock.destroy_node()
    assert len(arrived) > 5
    assert [v for _, v in executed] == [v for _, v in arrived]     # none overtaken
    delays = np.array([e for e, _ in executed]) - np.array([a for a, _ in arrived])
    assert delays.min() >= 0.05 - 1e-6 and delays.max() <= 0.07 + 0.03, delays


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
    # the stimulus: 0.6 s of the command, for the servo to settle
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


def test_the_mock_executes_joint_state_commands(ros):
    _, probe, context, executor = ros
    mock = MockBaxter(context=context, parameter_overrides=[
        Parameter('command_type', value='joint_state'),
        Parameter('command_topic', value=JOINT_STATE_COMMANDS)])
    executor.add_node(mock)
    publisher = probe.node.create_publisher(JointState, JOINT_STATE_COMMANDS, 10)
    names = list(reversed(ARM))                          # any order, by name
    velocity = {'right_s0': 0.1, 'right_w2': -0.2}
    try:                                                 # the stimulus: 0.3 s of commands
        probe.spin(0.3, lambda: publisher.publish(JointState(
            name=names, velocity=[velocity.get(n, 0.0) for n in names])))
    finally:
        executor.remove_node(mock)
        mock.destroy_node()
    np.testing.assert_allclose(mock.arm.velocity, [0.1, 0, 0, 0, 0, 0, -0.2])
    assert mock.arm.q[0] > THETA0[0] and mock.arm.q[6] < THETA0[6]


# --- fault injection: dropped states, latency, position noise -----------------------------

def run_mock(ros, seconds, **parameters):
    """Spin a mock with ``parameters``; return its timer ticks and (receipt ns, msg)s."""
    _, probe, context, executor = ros
    mock = MockBaxter(context=context, parameter_overrides=[
        Parameter(k, value=v) for k, v in parameters.items()])
    ticks = []
    publish = mock.publish_timer.callback
    mock.publish_timer.callback = lambda: (ticks.append(1), publish())
    received = []
    probe.node.create_subscription(
        JointState, '/robot/joint_states',
        lambda m: received.append((probe.node.get_clock().now().nanoseconds, m)), 1000)
    executor.add_node(mock)
    try:
        probe.spin(seconds)                             # the sampling window
    finally:
        executor.remove_node(mock)
        mock.destroy_node()
    seen = [-1, time.monotonic()]

    def quiet():                                        # nothing new for 50 ms: what was
        if len(received) != seen[0]:                    # still on its way has arrived
            seen[:] = [len(received), time.monotonic()]
        return time.monotonic() - seen[1] > 0.05
    probe.spin_until(quiet, 5.0, 'the states still on their way')
    return len(ticks), received


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def arm_positions(msg):
    q = dict(zip(msg.name, msg.position))
    return np.array([q[j] for j in ARM])


def test_without_faults_every_tick_publishes_the_pose_at_once(ros):
    ticks, received = run_mock(ros, 1.0)
    assert ticks > 30
    assert len(received) == ticks
    for _, msg in received:
        assert list(msg.name) == list(BAXTER_JOINTS)
        np.testing.assert_array_equal(arm_positions(msg), THETA0)


def test_dropped_states_are_about_the_share_asked_for(ros):
    ticks, received = run_mock(ros, 1.5, drop_probability=0.5, seed=3)
    assert ticks > 50
    # each tick is dropped with probability 0.5: 3 sigma either side (with seed 3 the
    # share kept stays within 1.9 sigma for any count of ticks from 50 to 400)
    kept = len(received) / ticks
    assert abs(kept - 0.5) < 3 * np.sqrt(0.25 / ticks), (len(received), ticks)
    # what arrives is whole and in order
    stamps = [stamp_ns(m) for _, m in received]
    assert all(b > a for a, b in zip(stamps, stamps[1:]))
    assert all(len(m.position) == len(BAXTER_JOINTS) for _, m in received)


def test_latency_delays_every_state_after_it_was_sampled(ros):
    latency = 0.2
    ticks, received = run_mock(ros, 1.5, latency=latency)
    # the first 0.2 s of samples are held back: fewer states than ticks, none early
    assert 0 < len(received) < ticks
    delays = np.array([(t - stamp_ns(m)) * 1e-9 for t, m in received])
    assert delays.min() >= latency - 1e-3, delays.min()
    stamps = [stamp_ns(m) for _, m in received]
    assert all(b > a for a, b in zip(stamps, stamps[1:]))
    # without the latency the same states arrive well within it (in-process DDS)
    _, baseline = run_mock(ros, 0.5)
    assert np.median([(t - stamp_ns(m)) * 1e-9 for t, m in baseline]) < 0.5 * latency


def test_position_noise_has_the_asked_spread_on_the_arm_only(ros):
    sigma = 0.01
    ticks, received = run_mock(ros, 1.0, position_noise=sigma)
    assert len(received) == ticks > 30
    noise = np.array([arm_positions(m) - THETA0 for _, m in received])
    assert noise.std() == pytest.approx(sigma, rel=0.2)
    assert abs(noise.mean()) < 3 * sigma / np.sqrt(noise.size)
    assert np.all(np.abs(noise).max(axis=0) > 0)              # every arm joint
    # a fresh draw every state, and the other joints untouched
    assert np.all(np.abs(np.diff(noise, axis=0)).max(axis=1) > 0)
    others = [j for j in BAXTER_JOINTS if j not in ARM]
    for _, msg in received:
        q = dict(zip(msg.name, msg.position))
        assert all(q[j] == 0.0 for j in others)


# --- as its own process -------------------------------------------------------------------

def test_controller_killed_the_mock_stops_the_arm_within_0_2_s(campaign):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    context = rclpy.context.Context()
    rclpy.init(context=context, args=[])
    node = rclpy.create_node('watcher', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    states = []
    node.create_subscription(JointState, '/robot/joint_states',
                             lambda m: states.append((time.monotonic(), m)), 100)
    processes = [subprocess.Popen([sys.executable, '-m',
                                   f'baxter_constrained_ctrl.nodes.{name}'], env=env)
                 for name in ('mock_baxter', 'controller_node')]
    try:
        def moving(msg):
            v = dict(zip(msg.name, msg.velocity))
            return any(abs(v[j]) > 0 for j in ARM)
        spin_until(executor, lambda: states and moving(states[-1][1]), 60.0,
                   'the arm moving (mock and controller started)')
        processes[1].send_signal(signal.SIGKILL)
        killed = time.monotonic()
        # observed for 0.5 s at least, until a state of the arm at rest
        spin_until(executor, lambda: time.monotonic() > killed + 0.5
                   and not moving(states[-1][1]), 5.0, 'the arm at rest after the kill')
        still = [t - killed for t, m in states if t > killed and moving(m)]
        stopped_after = max(still, default=0.0)
        assert stopped_after <= 0.2 + 0.02 + MARGIN_S
        assert not moving(states[-1][1])
    finally:
        for p in processes:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
                p.wait(timeout=10)
        node.destroy_node()
        executor.shutdown()
        rclpy.shutdown(context=context)
    campaign('controller killed with SIGKILL', 1, 'mock stops the arm within 0.2 s',
             f'last moving joint state {stopped_after * 1e3:.0f} ms after the kill')


@pytest.mark.parametrize('args, message', [
    (['-p', 'executor:=bogus'], "executor must be one of events, single_threaded, got 'bogus'"),
    (['-p', 'command_type:=bogus'], 'command_type must be one of'),
    (['-p', 'publish_rat_hz:=200.0'], 'unknown parameter(s) publish_rat_hz for mock_baxter'),
    (['-p', 'initial_joint_positions:=[5.0,0.0,0.0,0.0,0.0,0.0,0.0]'],
     'initial joint positions outside the joint limits [rad]: right_s0 = 5 not in'),
    (['-p', 'cpu_affinity:=one'], "cpu_affinity must be a list of CPUs such as '1' or '0,2-3'"),
])
def test_mock_refuses_bad_parameters(args, message):
    node_refuses('mock_baxter', args, message)


def test_the_mock_refuses_run_time_changes_it_would_ignore(ros):
    # only robot_enabled and estop act while it runs; the rest shape it at start-up
    _, probe, context, executor = ros
    mock = MockBaxter(context=context)
    executor.add_node(mock)
    try:
        for name, value in (('publish_rate_hz', 50.0), ('latency', 0.1), ('use_sim_time', True)):
            result = mock.set_parameters([Parameter(name, value=value)])[0]
            assert not result.successful
            assert result.reason == f'{name} is read at start-up; restart the node to change it'
            assert mock.describe_parameter(name).read_only or name == 'use_sim_time'
        assert mock.params['latency'] == 0.0
        assert mock.set_parameters([Parameter('estop', value=True)])[0].successful
        assert not mock.enabled and not mock.describe_parameter('estop').read_only
    finally:
        mock.destroy_node()
