"""
controller_node: joint states in, commands out; bad and lost input, parameters, services,
other commanders, the production period loop, shutdown.

In-process tests use the ``ros`` fixture (own context, single-threaded executor, bounded
spins; conftest.py) with the probe playing Baxter (ros_probe.py); the node runs as its
own process, as a launch file starts it, where its ``main()`` is the point (start-up
refusals, SIGTERM) and against mock_baxter killed and restarted. The scenarios of bad
and lost input record rows of the reliability table (`campaign` fixture).
"""

import math
import os
import signal
import subprocess
import sys
import time

from baxter_constrained_ctrl.factory import build_constrained_arm
from baxter_constrained_ctrl.nodes.controller_node import ControllerNode, StartupError
from baxter_constrained_ctrl.nodes.periodic import QuietTasks, spin_periodic
from baxter_constrained_ctrl.params import load_config
from baxter_constrained_ctrl.runtime.mock_arm import BAXTER_JOINTS
from builtin_interfaces.msg import Time
from helpers import node_refuses, THETA0
import numpy as np
import pytest
from rcl_interfaces.srv import SetParameters
import rclpy
from rclpy.parameter import Parameter
from ros_probe import ARM
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

TIMEOUT_S = 0.1          # joint_state_timeout of the bad- and lost-input scenarios
PERIOD_S = 0.01
MARGIN_S = 0.03          # DDS delivery and executor scheduling on a loaded 2-core machine

# The probe listens for Float64MultiArray on the default command topic, and one process
# cannot hold one topic with two types: the JointState commands go to a topic of their own.
JOINT_STATE_COMMANDS = '/test/joint_state_commands'


# --- joint states in, commands out --------------------------------------------------------

def test_shuffled_full_baxter_joint_state_is_matched_by_name(ros):
    make, probe, *_ = ros
    # body anchor: the command keeps n.v_C = 0 exactly at the state it was computed for
    # (with the world anchor it is -k_c g, the feedback of section 9)
    node = make(controller='closed_form', constraint_anchor='body')
    probe.spin(1.0, probe.publish)
    assert node.loop.mode == 'tracking'
    np.testing.assert_allclose(node.loop._input.q, THETA0)
    moving = [c for _, c in probe.commands if np.abs(c).max() > 0]
    assert moving, 'the controller never commanded a motion'
    assert all(c.size == 7 and np.all(np.isfinite(c)) for _, c in probe.commands)
    assert probe.metrics and probe.metrics[-1]['constraint_velocity_mm_s'] < 1e-9


def test_joint_state_commands_name_the_joints_and_carry_the_velocities(ros):
    make, probe, *_ = ros
    commands = []
    probe.node.create_subscription(JointState, JOINT_STATE_COMMANDS,
                                   lambda m: commands.append(m), 100)
    # body anchor, no prediction: computed at the state received (theta(0)), the command
    # keeps n . v_C = 0 there
    node = make(controller='closed_form', command_type='joint_state',
                command_topic=JOINT_STATE_COMMANDS, constraint_anchor='body',
                delay_compensation=False)
    probe.spin(1.0, probe.publish)
    assert node.loop.mode == 'tracking'
    assert len(commands) > 20
    assert probe.commands == []                         # nothing as Float64MultiArray
    evaluation = build_constrained_arm(load_config(None)).evaluate(THETA0)
    moving = 0
    for msg in commands:
        assert list(msg.name) == ARM
        assert len(msg.velocity) == 7 and len(msg.position) == len(msg.effort) == 0
        assert msg.header.stamp.sec > 0
        velocity = np.array(msg.velocity)
        assert np.all(np.isfinite(velocity)) and np.all(np.abs(velocity) <= 4.0)
        assert abs(evaluation.constraint_velocity(velocity)[0]) < 1e-12
        moving += bool(np.abs(velocity).max() > 1e-3)
    assert moving > 10                                   # it did command a motion


# --- bad and lost joint states ------------------------------------------------------------

def good_positions(names):
    full = dict.fromkeys(BAXTER_JOINTS, 0.3)
    full.update(zip(ARM, THETA0))
    return [full.get(n, 0.3) for n in names]


def bad_inputs():
    """(name, what the diagnostic must say, publish(probe)) for every kind of bad state."""
    names = list(BAXTER_JOINTS)

    def with_arm_value(value):
        def publish(probe):
            q = THETA0.copy()
            q[2] = value
            probe.publish(q)
        return publish

    def raw(n, p, stamp=None):
        return lambda probe: probe.publish(names=n, positions=p, stamp=stamp)
    left_only = [n for n in names if not n.startswith('right_')]
    missing = [n for n in names if n != 'right_e1']
    duplicated = names + ['right_s0']
    past = Time(sec=1, nanosec=0)
    return [
        ('NaN position', 'non-finite', with_arm_value(math.nan)),
        ('Inf position', 'non-finite', with_arm_value(math.inf)),
        ('missing arm joint', 'missing arm joints', raw(missing, good_positions(missing))),
        ('duplicate names', 'duplicate joint names',
         raw(duplicated, good_positions(duplicated))),
        ('names and positions of different lengths', 'names but',
         raw(names, good_positions(names)[:-3])),
        ('empty message', 'empty joint state', raw([], [])),
        ('positions outside the joint limits', 'outside the joint limits',
         with_arm_value(3.5)),
        ('timestamp going backwards', 'went backwards',
         raw(names, good_positions(names), past)),
        ('joint state of the left arm only', 'missing arm joints',
         raw(left_only, good_positions(left_only))),
    ]


@pytest.mark.parametrize('name, message, publish_bad', bad_inputs(),
                         ids=[b[0] for b in bad_inputs()])
def test_bad_joint_states_give_zero_commands_a_diagnostic_and_recovery(
        ros, campaign, name, message, publish_bad):
    make, probe, *_ = ros
    node = make(controller='closed_form', joint_state_timeout=TIMEOUT_S)
    probe.spin(0.5, probe.publish)
    assert node.loop.mode == 'tracking'
    tries = 3
    for _ in range(tries):
        diagnostics_before = len(probe.diagnostics)
        bad_from = time.monotonic()
        probe.spin(0.3, lambda: publish_bad(probe))
        bad_until = time.monotonic()
        during = probe.commands_between(bad_from + PERIOD_S + MARGIN_S, bad_until)
        assert during and all(np.all(c == 0.0) for c in during), name
        messages = [s.message for s in probe.diagnostics[diagnostics_before:]]
        assert any(message in m for m in messages), (name, messages[-3:])
        assert 'invalid_input' in probe.faults(diagnostics_before) or \
            'stale_input' in probe.faults(diagnostics_before)
        probe.spin(0.5, probe.publish)
        after = probe.commands_between(bad_until + 0.3, time.monotonic())
        assert node.loop.mode == 'tracking' and any(np.abs(c).max() > 0 for c in after)
    campaign(f'joint state: {name}', tries,
             'zeros while bad, diagnostic names it, recovery on good input',
             f'zeros ({len(during)} commands in the last bad window), "{message}" in '
             '/diagnostics, tracking resumed')


@pytest.mark.parametrize('pattern', ['stops', 'slows to 5 Hz', 'bursts', 'restarts'])
def test_stale_and_lost_input_zero_the_command_in_time_and_resume(ros, campaign, pattern):
    make, probe, *_ = ros
    node = make(controller='closed_form', joint_state_timeout=TIMEOUT_S)
    probe.spin(0.5, probe.publish)
    assert node.loop.mode == 'tracking'
    latest_zero = []
    for _ in range(3):
        if pattern in ('stops', 'restarts'):
            gaps = [0.4 if pattern == 'stops' else 1.0]
            feed = [probe.publish]
        elif pattern == 'slows to 5 Hz':
            gaps = [0.2] * 4
            feed = [probe.publish] * 4
        else:                                       # 10 states at once, then silence
            gaps = [0.3] * 2
            feed = [lambda: [probe.publish() for _ in range(10)]] * 2
        for gap, publish in zip(gaps, feed):
            publish()
            last = time.monotonic()
            probe.spin(gap)
            deadline = last + TIMEOUT_S + PERIOD_S + MARGIN_S
            late = probe.commands_between(deadline, last + gap)
            assert late and all(np.all(c == 0.0) for c in late), pattern
            moving = [t for t, c in probe.commands if last <= t and np.abs(c).max() > 0]
            latest_zero.append((max(moving) - last) if moving else 0.0)
        assert 'stale_input' in probe.faults()
        probe.spin(0.6, probe.publish)
        assert node.loop.mode == 'tracking', pattern
    campaign(f'joint states {pattern}', 3,
             f'zero within timeout ({TIMEOUT_S} s) + one period; resume',
             f'last non-zero command {max(latest_zero) * 1e3:.0f} ms after the last state; '
             'tracking resumed')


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


# --- parameters ---------------------------------------------------------------------------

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
    assert node.loop.config.alpha == 0.9 and node.loop._controller.gains.alpha == 0.9
    assert node.set_parameters([Parameter('controller', value='closed_form')])[0].successful
    assert node.loop.controller_name == 'closed_form'


@pytest.mark.parametrize('name, value, reason', [
    ('alpha', 1.5, 'alpha'), ('alpha', -0.1, 'alpha'), ('kp', 0.0, 'kp must be > 0'),
    ('kp', -5.0, 'kp'), ('delta', 0.0, 'delta must be > 0'),
    ('controller', 'pid', 'controller must be one of'), ('rate_hz', 0.0, 'read at start-up'),
])
def test_bad_parameters_at_run_time_are_refused(ros, campaign, name, value, reason):
    make, *_ = ros
    node = make()
    before = node.loop.config.values[name]
    result = node.set_parameters([rclpy.parameter.Parameter(name, value=value)])[0]
    assert not result.successful and reason in result.reason
    assert node.loop.config.values[name] == before
    campaign(f'parameter at run time: {name} = {value!r}', 1, 'refused with the reason, old '
             'value kept', f'refused: "{result.reason}"')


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


@pytest.mark.parametrize('argument, message', [
    ('alpha:=1.5', 'alpha'), ('kp:=-1.0', 'kp'), ('rate_hz:=0.0', 'rate_hz'),
    ('controller:=pid', 'controller must be one of'),
    ('constraint_normals:=[0.0,0.0,0.0]', 'zero length'),
])
def test_bad_parameters_at_start_up_stop_the_node_with_a_message(campaign, argument, message):
    result = subprocess.run(
        [sys.executable, '-m', 'baxter_constrained_ctrl.nodes.controller_node', '--ros-args',
         '-p', argument], capture_output=True, text=True, timeout=60,
        env=dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST'))
    assert result.returncode == 2
    assert 'refusing to start' in result.stderr and message in result.stderr
    assert 'Traceback' not in result.stderr
    line = next(x for x in result.stderr.splitlines() if 'refusing' in x)
    campaign(f'parameter at start-up: {argument}', 1, 'node exits with a clear message',
             f'exit 2: "{line.strip()[:90]}"')


@pytest.mark.parametrize('args, message', [
    (['-p', 'trajectory:=waypoints', '-p', 'waypoints_file:=/nonexistent.csv'],
     'cannot read waypoints file /nonexistent.csv'),
    (['-p', 'trajectory:=waypoints'], 'trajectory is waypoints but waypoints_file is empty'),
    (['-p', 'alpah:=0.9'], 'unknown parameter(s) alpah for controller_node'),
    (['--params-file', '/nonexistent.yaml'], "Couldn't parse params file"),
    (['-p', 'joint_state_topic:='], "Couldn't parse parameter override rule"),
    (['-p', 'command_topic:=bad topic'], 'Invalid topic name'),
])
def test_controller_node_refuses_bad_parameters(args, message):
    node_refuses('controller_node', args, message)


def test_controller_node_refuses_a_waypoints_file_of_random_bytes(tmp_path):
    path = tmp_path / 'random.csv'
    path.write_bytes(bytes(range(256)) * 4)
    node_refuses('controller_node', ['-p', 'trajectory:=waypoints', '-p',
                                f'waypoints_file:={path}'], 'not a text file of waypoints',
            tmp_path)


def test_controller_node_refuses_invalid_yaml(tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text('controller_node: [\n')
    node_refuses('controller_node', ['--params-file', str(path)], "Couldn't parse params file",
            tmp_path)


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


# --- services, other commanders -----------------------------------------------------------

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


def test_the_production_housekeeping_halts_beside_another_commander(ros):
    make, probe, context, executor = ros
    # as main() runs it: the graph check between the periods (QuietTasks), not on a timer
    node = ControllerNode(own_timer=False, context=context, parameter_overrides=[
        Parameter('controller', value='closed_form')])
    executor.add_node(node)
    assert [(period, callback.__name__) for period, callback in node.housekeeping] == [
        (0.5, '_publish_markers'), (0.5, '_check_other_commanders')]
    tasks = QuietTasks(node.housekeeping)
    periods = []

    def on_period(scheduled, started, skipped):
        periods.append(scheduled)
        node.run_period(scheduled, started, skipped)

    def between(quiet_s):
        probe.publish()
        tasks(quiet_s)
    try:
        make(controller='closed_form')                   # a second one on the same topic
        spin_periodic(executor, node.period_s, on_period,
                      lambda: len(periods) < 1.5 / node.period_s, between=between)
    finally:
        executor.remove_node(node)
        node.destroy_node()
    assert tasks.runs[1] >= 2                            # every 0.5 s, from 0.5 s on
    refused = node.loop.start(time.monotonic())
    assert 'one controller per arm' in refused and '/controller_node' in refused


# --- the production period loop -----------------------------------------------------------

def test_the_production_period_loop_runs_or_counts_every_period(ros):
    _, probe, context, executor = ros
    # the node as main() builds it: no rclpy timer, the periods from spin_periodic
    node = ControllerNode(own_timer=False, context=context, parameter_overrides=[
        Parameter('controller', value='closed_form')])
    executor.add_node(node)
    periods = []

    def on_period(scheduled, started, skipped):
        periods.append((scheduled, skipped))
        node.run_period(scheduled, started, skipped)
    try:
        for _ in range(20):                              # a first state, as from the robot
            probe.publish()
            executor.spin_once(timeout_sec=0.01)
        overruns = spin_periodic(executor, node.period_s, on_period,
                                 lambda: len(periods) < 300,
                                 between=lambda quiet_s: probe.publish())
        end = time.monotonic() + 5.0
        while len(probe.commands) < len(periods) and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)         # the last commands, on their way
    finally:
        executor.remove_node(node)
        node.destroy_node()
    scheduled = np.array([s for s, _ in periods])
    skipped = np.array([k for _, k in periods])
    grid = (scheduled - scheduled[0]) / node.period_s
    np.testing.assert_allclose(grid, np.round(grid), atol=1e-6)     # on one grid
    # every slot of the grid ran or was counted as skipped, and the node counted them too
    assert len(periods) + skipped.sum() == round(grid[-1]) + 1
    assert node.skipped_periods == overruns.total == skipped.sum()
    assert skipped[0] == 0 and np.all(np.diff(np.round(grid)) == skipped[1:] + 1)
    # one command per period that ran, and the loop tracked
    assert node.loop.mode == 'tracking'
    assert len(probe.commands) == len(periods)
    assert sum(np.abs(c).max() > 0 for _, c in probe.commands) > 200


# --- shutdown -----------------------------------------------------------------------------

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


def test_sigterm_makes_the_controller_send_a_zero_command_and_exit(ros):
    _, probe, context, executor = ros
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    node = subprocess.Popen([sys.executable, '-m', 'baxter_constrained_ctrl.nodes.'
                             'controller_node', '--ros-args', '-p', 'controller:=closed_form'],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and not any(
                np.abs(c).max() > 0 for _, c in probe.commands[-5:]):
            probe.spin(0.1, probe.publish)
        assert any(np.abs(c).max() > 0 for _, c in probe.commands), 'it never moved the arm'
        node.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + 30.0
        while node.poll() is None and time.monotonic() < deadline:
            probe.spin(0.05, probe.publish)
        probe.spin(0.5)                                  # what it sent last, delivered
    finally:
        if node.poll() is None:
            node.kill()
        out, err = node.communicate(timeout=30)
    assert node.returncode == 0, err
    assert 'Traceback' not in err
    last = probe.commands[-1][1]
    assert last.shape == (7,)
    np.testing.assert_array_equal(last, 0.0)
    assert np.abs(probe.commands[-2][1]).max() > 0       # it was moving until then


# --- against mock_baxter killed and restarted ---------------------------------------------

def first_half_second(commands):
    """Largest joint speed of each command in the first 0.5 s of motion."""
    start = next(t for t, c in commands if np.abs(c).max() > 0)
    return [np.abs(c).max() for t, c in commands if start <= t <= start + 0.5]


def test_mock_killed_and_restarted_the_controller_resumes_without_a_jump(ros, campaign):
    make, probe, context, executor = ros
    # no self-motion ramp: with it the first command scales with the microseconds between
    # the start and the first period, and two starts cannot be compared to 1e-6
    node = make(controller='qp', joint_state_timeout=TIMEOUT_S, self_motion_ramp=0.0)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    mock = subprocess.Popen([sys.executable, '-m', 'baxter_constrained_ctrl.nodes.mock_baxter'],
                            env=env)
    try:
        probe.spin(8.0)
        assert node.loop.mode == 'tracking'
        first_run = first_half_second(probe.commands)
        mock.send_signal(signal.SIGKILL)
        mock.wait()
        killed = time.monotonic()
        probe.spin(0.5)
        assert 'stale_input' in probe.faults()
        assert all(np.all(c == 0) for c in probe.commands_between(
            killed + TIMEOUT_S + PERIOD_S + MARGIN_S, time.monotonic()))
        mock = subprocess.Popen([sys.executable, '-m',
                                 'baxter_constrained_ctrl.nodes.mock_baxter'], env=env)
        restarted = time.monotonic()
        deadline = restarted + 10.0
        while node.loop.mode != 'tracking' and time.monotonic() < deadline:
            probe.spin(0.005)
        assert node.loop.mode == 'tracking'
        # the start that resumed: read now, since a later stall on a loaded machine may
        # (rightly) re-anchor at wherever the arm has moved to by then
        resumed_from = node.loop._trajectory.sample(0).position_m
        probe.spin(1.0)
        np.testing.assert_allclose(resumed_from,
                                   build_constrained_arm(node.loop.config)
                                   .evaluate(THETA0).tool_position_m, atol=1e-3)
        resumed = first_half_second([(t, c) for t, c in probe.commands if t > restarted])
        # no jump: the resumed run opens exactly as a fresh start from that pose does
        assert resumed[0] == pytest.approx(first_run[0], rel=1e-6)
        assert max(resumed) <= 1.0 + 1e-9
    finally:
        mock.send_signal(signal.SIGINT)
        mock.wait(timeout=10)
    campaign('mock killed and restarted at another pose', 1, 'stale reported, then resume '
             'from the new pose without a jump', f'stale_input, zeros, re-anchored at the '
             f'new pose; first command {resumed[0]:.4f} rad/s as at a fresh start '
             f'({first_run[0]:.4f})')
