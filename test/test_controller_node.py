"""
controller_node: joint states in, commands out, whatever the input, parameters or shutdown.

Joint states matched by name, bad and lost input, parameters, services, other commanders,
the production period loop, the zero command on shutdown. In-process tests use the
``ros`` fixture (own context, single-threaded executor, bounded spins; conftest.py) with
the probe playing Baxter (ros_probe.py). The node runs as its own process, as a launch
file starts it, where its ``main()`` is the point (start-up refusals, SIGTERM), and
against mock_baxter killed and restarted. The scenarios of bad and lost input record
rows of the reliability table (`campaign` fixture).
"""

import math
import os
import re
import signal
import subprocess
import sys
import time

from baxter_constrained_ctrl.factory import build_constrained_arm
from baxter_constrained_ctrl.nodes.controller_node import ControllerNode, StartupError
from baxter_constrained_ctrl.nodes.periodic import QuietTasks, spin_periodic
from baxter_constrained_ctrl.params import CONTROLLER_PARAMETERS, load_config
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
LEASE_WAIT_S = 30.0      # a killed participant leaves the graph within its lease (20 s default)
BAD_S = 0.2              # how long each bad joint state is published

# The probe listens for Float64MultiArray on the default command topic, and one process
# cannot hold one topic with two types: the JointState commands go to a topic of their own.
JOINT_STATE_COMMANDS = '/test/joint_state_commands'


# --- joint states in, commands out --------------------------------------------------------

def test_shuffled_full_baxter_joint_state_is_matched_by_name(ros):
    make, probe, *_ = ros
    # body anchor: the command keeps n.v_C = 0 exactly at the state it was computed for
    # (with the world anchor it is -k_c g, the feedback of section 9)
    node = make(controller='closed_form', constraint_anchor='body')
    probe.spin_until(lambda: sum(np.abs(c).max() > 0 for _, c in probe.commands) >= 10
                     and probe.metrics, 10.0, '10 commands of motion', probe.publish)
    assert node.loop.mode == 'tracking'
    # the arm's angles, found by name among Baxter's 17 in shuffled order (a wrong match
    # takes another joint's 0.3 rad); the probe's arm moved on a little since
    np.testing.assert_allclose(node.loop.gate.latest.q, probe.arm_q(), atol=1e-3)
    assert all(c.size == 7 and np.all(np.isfinite(c)) for _, c in probe.commands)
    assert probe.metrics[-1]['constraint_velocity_mm_s'] < 1e-9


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
    probe.spin_until(lambda: len(commands) > 20 and sum(
        np.abs(m.velocity).max() > 1e-3 for m in commands if len(m.velocity)) > 10,
        10.0, '20 JointState commands, 10 of them moving', probe.publish)
    assert node.loop.mode == 'tracking'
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

    def raw(n, p, stamp_s=None):
        # stamp_s: one stamp for a burst of bad states, this many seconds from the time of
        # the burst's first (None: now)
        first = [0, -1.0]                  # the burst's first time [ns], the last call [s]

        def publish(probe):
            stamp = None
            if stamp_s is not None:
                if time.monotonic() - first[1] > 0.1:
                    first[0] = probe.node.get_clock().now().nanoseconds
                first[1] = time.monotonic()
                at_ns = first[0] + int(stamp_s * 1e9)
                stamp = Time(sec=at_ns // 10 ** 9, nanosec=at_ns % 10 ** 9)
            probe.publish(names=n, positions=p, stamp=stamp)
        return publish
    left_only = [n for n in names if not n.startswith('right_')]
    missing = [n for n in names if n != 'right_e1']
    duplicated = names + ['right_s0']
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
         raw(names, good_positions(names), -0.05)),
        ('stamped long ago (a clock behind)', 'in the past of this node',
         raw(names, good_positions(names), -2.0)),
        ('stamped ten years ahead (a clock ahead)', 'in the future of this node',
         raw(names, good_positions(names), 3.0e8)),
        ('joint state of the left arm only', 'missing arm joints',
         raw(left_only, good_positions(left_only))),
    ]


@pytest.mark.parametrize('name, message, publish_bad', bad_inputs(),
                         ids=[b[0] for b in bad_inputs()])
def test_bad_joint_states_give_zero_commands_a_diagnostic_and_recovery(
        ros, campaign, name, message, publish_bad):
    make, probe, *_ = ros
    node = make(controller='closed_form', joint_state_timeout=TIMEOUT_S)
    probe.spin_until(lambda: node.loop.mode == 'tracking' and probe.moving_since(0), 10.0,
                     'tracking', probe.publish)
    tries = 3
    for _ in range(tries):
        diagnostics_before = len(probe.diagnostics)
        bad_from = time.monotonic()
        probe.spin(BAD_S, lambda: publish_bad(probe))      # the stimulus: only bad states
        bad_until = time.monotonic()
        during = probe.commands_between(bad_from + PERIOD_S + MARGIN_S, bad_until)
        assert during and all(np.all(c == 0.0) for c in during), name
        messages = [s.message for s in probe.diagnostics[diagnostics_before:]]
        assert any(message in m for m in messages), (name, messages[-3:])
        assert probe.faults(diagnostics_before) & {'invalid_input', 'stale_input',
                                                   'clock_offset'}
        # recovered: still moving 0.3 s after the last bad state
        probe.spin_until(lambda: probe.moving_since(bad_until + 0.3), 10.0,
                         f'a non-zero command 0.3 s after {name}', probe.publish)
        assert node.loop.mode == 'tracking'
    campaign(f'joint state: {name}', tries,
             'zeros while bad, diagnostic names it, recovery on good input',
             f'zeros ({len(during)} commands in the last bad window), "{message}" in '
             '/diagnostics, tracking resumed')


@pytest.mark.parametrize('pattern', ['stops', 'slows to 5 Hz', 'bursts', 'restarts'])
def test_stale_and_lost_input_zero_the_command_in_time_and_resume(ros, campaign, pattern):
    make, probe, *_ = ros
    node = make(controller='closed_form', joint_state_timeout=TIMEOUT_S)
    probe.spin_until(lambda: node.loop.mode == 'tracking' and probe.moving_since(0), 10.0,
                     'tracking', probe.publish)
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
            probe.spin(gap)                         # the stimulus: no state for the gap
            deadline = last + TIMEOUT_S + PERIOD_S + MARGIN_S
            late = probe.commands_between(deadline, last + gap)
            assert late and all(np.all(c == 0.0) for c in late), pattern
            moving = [t for t, c in probe.commands if last <= t and np.abs(c).max() > 0]
            latest_zero.append((max(moving) - last) if moving else 0.0)
        assert 'stale_input' in probe.faults()
        fresh = time.monotonic()
        probe.spin_until(lambda: node.loop.mode == 'tracking' and probe.moving_since(fresh),
                         10.0, f'tracking again after the input {pattern}', probe.publish)
    campaign(f'joint states {pattern}', 3,
             f'zero within timeout ({TIMEOUT_S} s) + one period; resume',
             f'last non-zero command {max(latest_zero) * 1e3:.0f} ms after the last state; '
             'tracking resumed')


def test_interleaved_invalid_states_pause_the_task_and_no_lunge_follows(ros):
    # 3 s of joint states alternately valid and invalid (NaN): the command is zero while
    # the task is paused, and the path's clock stands still, so clean input brings no
    # catch-up at the speed box (it did: 32-60 mm of error at 1 rad/s)
    make, probe, *_ = ros
    # path_tolerance 2 cm: this in-process arm, in bursts on a loaded executor, once moved
    # 5.1 mm on while the task was paused, and the resume was (rightly) refused
    node = make(controller='qp', joint_state_timeout=TIMEOUT_S, path_tolerance=0.02)
    probe.spin_until(lambda: node.loop.mode == 'tracking' and probe.moving_since(0), 10.0,
                     'tracking', probe.publish)
    probe.spin(3.0, probe.publish)                  # clean tracking, into the figure-8
    window = time.monotonic()
    probe.spin(1.0, probe.publish)                  # the last clean second: the reference
    before = max(np.abs(c).max() for c in probe.commands_between(window, time.monotonic()))
    flip = [False]

    def interleaved():
        flip[0] = not flip[0]
        q = probe.arm_q()
        if flip[0]:
            q[2] = math.nan
        probe.publish(q)
    probe.spin(3.0, interleaved)                    # the stimulus
    clean = time.monotonic()
    probe.spin(1.5, probe.publish)                  # clean again: where a lunge would be
    # (from 0.2 s on: this in-process arm and controller share one loaded executor, whose
    # first periods after the stimulus come in bursts; the lunge this guards against ran
    # at the 1 rad/s box for seconds)
    after = max(np.abs(c).max() for c in probe.commands_between(clean + 0.2,
                                                                time.monotonic()))
    probe.spin(0.5, probe.publish)
    assert after <= 2.0 * before, (before, after)
    assert node.loop.mode == 'tracking', [s.message for s in probe.diagnostics[-3:]]
    assert node.loop.start_pose_rad is not None
    errors = [m['error_norm_mm'] for m in probe.metrics[-100:]]
    assert errors and max(errors) <= 2.0                    # on the path it was on


def test_watchdog_zeroes_the_command_on_stale_input_and_resumes(ros):
    make, probe, *_ = ros
    node = make(controller='closed_form', joint_state_timeout=0.1)
    probe.spin_until(lambda: node.loop.mode == 'tracking' and probe.moving_since(0), 10.0,
                     'tracking', probe.publish)
    silence = time.monotonic()
    probe.spin(0.4)                                   # the stimulus: the publisher stops
    late = [c for t, c in probe.commands if t > silence + 0.1 + 0.02]
    assert late and all(np.all(c == 0) for c in late)
    assert 'stale_input' in probe.faults()
    probe.spin_until(lambda: probe.moving_since(silence + 0.45), 10.0,    # fresh states
                     'a non-zero command once fresh states return', probe.publish)
    assert node.loop.mode == 'tracking'


# --- parameters ---------------------------------------------------------------------------

BAD_PARAMETERS = [
    # (how it is set, name, value, what the reason must say). 'run time': set_parameters on
    # the running node; 'service': its ~/set_parameters over DDS; 'start-up': the node built
    # in this process with it; 'command line': the node's own process with -p name:=value
    ('run time', 'alpha', 1.5, 'alpha'),
    ('run time', 'alpha', -0.1, 'alpha'),
    ('run time', 'kp', 0.0, 'kp must be > 0'),
    ('run time', 'kp', -2.0, 'kp'),
    ('run time', 'kp', -5.0, 'kp'),
    ('run time', 'delta', 0.0, 'delta must be > 0'),
    ('run time', 'controller', 'pid', 'controller must be one of'),
    ('run time', 'controller', 'sqp', 'controller sqp is an offline reference only'),
    ('run time', 'rate_hz', 0.0, 'read at start-up'),
    ('run time', 'rate_hz', 50.0, 'rate_hz is read at start-up'),
    ('service', 'alpha', 2.0, 'alpha'),
    ('start-up', 'alpha', 1.5, 'alpha'),
    ('start-up', 'controller', 'pid', 'controller must be one of'),
    ('start-up', 'constraint_normals', [0.0, 0.0, 0.0], 'zero length'),
    ('start-up', 'kp', 0.0, 'kp must be > 0'),
    ('command line', 'alpha', '1.5', 'alpha'),
    ('command line', 'kp', '-1.0', 'kp'),
    ('command line', 'rate_hz', '0.0', 'rate_hz'),
    ('command line', 'controller', 'pid', 'controller must be one of'),
    ('command line', 'constraint_normals', '[0.0,0.0,0.0]', 'zero length'),
    ('run time', 'cpu_affinity', '0', 'cpu_affinity is read at start-up'),
    ('service', 'rate_hz', 50.0, 'rate_hz is read at start-up; restart the node to change it'),
    ('start-up', 'cpu_affinity', 'one', "cpu_affinity must be a list of CPUs such as '1' or "
     "'0,2-3' ('' = any), got 'one'"),
    ('command line', 'cpu_affinity', '0;1', "cpu_affinity must be a list of CPUs such as '1' "
     "or '0,2-3'"),
]


@pytest.mark.parametrize('how, name, value, reason', BAD_PARAMETERS,
                         ids=[f'{how}: {name}={value}' for how, name, value, _ in BAD_PARAMETERS])
def test_a_bad_parameter_is_refused_with_the_reason_and_changes_nothing(
        ros, campaign, how, name, value, reason):
    make, probe, *_ = ros
    if how == 'command line':                   # exit 2 and one line, never a traceback
        node_refuses('controller_node', ['-p', f'{name}:={value}'], reason)
        return
    if how == 'start-up':
        with pytest.raises(StartupError, match=re.escape(reason)):
            make(**{name: value})
        return
    node = make()
    before = node.get_parameter(name).value, node.loop.config.values[name]
    if how == 'run time':
        result = node.set_parameters([Parameter(name, value=value)])[0]
    else:
        client = probe.node.create_client(SetParameters, '/controller_node/set_parameters')
        assert client.wait_for_service(timeout_sec=10.0), 'no /controller_node/set_parameters'
        future = client.call_async(SetParameters.Request(
            parameters=[Parameter(name, value=value).to_parameter_msg()]))
        probe.spin_until(future.done, 10.0, 'the answer of /controller_node/set_parameters')
        result = future.result().results[0]
    assert not result.successful and reason in result.reason, result.reason
    assert (node.get_parameter(name).value, node.loop.config.values[name]) == before
    campaign(f'parameter at {how}: {name} = {value!r}', 1, 'refused with the reason, old '
             'value kept', f'refused: "{result.reason}"')


def test_start_up_parameters_are_advertised_read_only_and_still_set_at_start(ros):
    make, *_ = ros
    node = make(rate_hz=50.0, alpha=0.3)
    assert node.loop.config.rate_hz == 50.0 and node.loop.config.alpha == 0.3
    assert node.describe_parameter('rate_hz').read_only
    assert not node.describe_parameter('alpha').read_only
    read_only = {p.name for p in node.describe_parameters(list(node._parameters))
                 if p.read_only}
    assert read_only >= {spec.name for spec in CONTROLLER_PARAMETERS if not spec.dynamic}
    assert not read_only & {spec.name for spec in CONTROLLER_PARAMETERS if spec.dynamic}


def test_use_sim_time_is_refused_at_run_time(ros):
    # the node's clock is chosen when it starts: a change would go unnoticed by the loop
    make, *_ = ros
    node = make()
    result = node.set_parameters([Parameter('use_sim_time', value=True)])[0]
    assert not result.successful
    assert result.reason == 'use_sim_time is read at start-up; restart the node to change it'
    assert node.get_parameter('use_sim_time').value is False


def test_the_console_says_while_no_joint_states_arrive(ros, capfd):
    make, probe, *_ = ros
    make()
    said = []

    def heard():
        said.append(capfd.readouterr().err)
        return 'waiting for joint states on /robot/joint_states (none has arrived yet)' in \
            ''.join(said)
    probe.spin_until(heard, 10.0, 'the controller saying it waits for joint states')


def test_a_good_parameter_at_run_time_reaches_the_loop_and_the_controller(ros):
    make, *_ = ros
    node = make()
    assert node.set_parameters([Parameter('alpha', value=0.9)])[0].successful
    assert node.get_parameter('alpha').value == 0.9
    assert node.loop.config.alpha == 0.9 and node.loop.controller.gains.alpha == 0.9
    assert node.set_parameters([Parameter('controller', value='closed_form')])[0].successful
    assert node.loop.controller_name == 'closed_form'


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


def test_a_rate_this_machine_cannot_hold_is_refused_with_the_figures_or_reported(ros):
    # the QP at 2 kHz: a 0.25 ms budget (step_budget 0.5 of T) for a step of 0.3-1 ms here
    make, probe, *_ = ros
    with pytest.raises(StartupError) as refused:
        make(controller='qp', rate_hz=2000.0)
    why = str(refused.value)
    assert 'the control step takes' in why and 'more than step_budget 0.5 of the period' \
        in why and 'T = 0.5 ms' in why
    held = float(re.search(r'holds at most (\d+) Hz here', why).group(1))
    assert 0.0 < held < 2000.0
    # allowed to overload, as main() runs it (its own grid): it runs, and says so
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    node = subprocess.Popen([sys.executable, '-m', 'baxter_constrained_ctrl.nodes.'
                             'controller_node', '--ros-args', '-p', 'rate_hz:=2000.0', '-p',
                             'allow_overload:=true'], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    try:
        probe.spin_until(lambda: 'overloaded' in probe.last_faults() or node.poll() is not
                         None, 60.0, 'the fault overloaded', probe.publish)
        assert node.poll() is None
        status = [s for s in probe.diagnostics if 'overloaded' in s.message][-1]
        assert 'periods overran their 0.5 ms' in status.message
    finally:
        node.send_signal(signal.SIGINT)
        try:
            _, err = node.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            # it did not stop: fail, without leaving a 2 kHz SCHED_FIFO loop to the tests
            # after this one
            node.kill()
            node.communicate()
            raise
    assert 'running anyway (allow_overload)' in err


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
    probe.spin_until(lambda: node.loop.mode == 'tracking', 10.0, 'tracking', probe.publish)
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
    probe.spin(0.3, probe.publish)                 # observed for 0.3 s: idle, nothing moves
    assert node.loop.mode == 'idle'
    assert all(np.all(c == 0) for _, c in probe.commands)
    start = probe.node.create_client(Trigger, '/controller_node/start')
    stop = probe.node.create_client(Trigger, '/controller_node/stop')
    assert start.wait_for_service(timeout_sec=10.0) and stop.wait_for_service(timeout_sec=10.0)
    future = start.call_async(Trigger.Request())
    probe.spin_until(future.done, 10.0, 'the answer of ~/start', probe.publish)
    assert future.result().success
    probe.spin_until(lambda: node.loop.mode == 'tracking' and probe.moving_since(0), 10.0,
                     'tracking after ~/start', probe.publish)
    future = stop.call_async(Trigger.Request())
    probe.spin_until(future.done, 10.0, 'the answer of ~/stop', probe.publish)
    assert future.result().success and node.loop.mode == 'idle'
    # a zero command after the stop: every command published before it has arrived too
    count = len(probe.commands)
    probe.spin_until(lambda: len(probe.commands) > count and not np.any(probe.commands[-1][1]),
                     10.0, 'a zero command after ~/stop', probe.publish)
    count = len(probe.commands)
    probe.spin(0.3, probe.publish)                 # observed for 0.3 s: it stays zero
    assert all(np.all(c == 0) for _, c in probe.commands[count:])


def test_two_controllers_on_one_arm_both_halt_and_name_the_nodes(ros):
    make, probe, *_ = ros
    first = make(controller='closed_form')
    second = make(controller='closed_form', alpha=0.1)     # the same node name, as by hand

    def named():
        return [s.message for s in probe.diagnostics if 'other_commander' in s.message]
    halted = probe.spin_until(
        lambda: first.loop.mode == second.loop.mode == 'idle' and named(), 10.0,
        'both controllers halted on other_commander', probe.publish)
    probe.spin(0.5, probe.publish)                 # observed for 0.5 s: they stay halted
    for node in (first, second):
        assert node.loop.mode == 'idle'
    assert 'other_commander' in probe.faults()
    status = named()[-1]
    assert '/controller_node, /controller_node' in status and 'one controller per arm' in status
    late = [c for t, c in probe.commands if t > halted + MARGIN_S]
    assert late and all(np.all(c == 0) for c in late)


def test_a_second_joint_state_publisher_halts_with_both_names_and_clears(ros):
    make, probe, context, executor = ros
    node = make(controller='closed_form', trajectory='hold')
    probe.spin_until(lambda: node.loop.mode == 'tracking', 10.0, 'tracking', probe.publish)
    player = rclpy.create_node('bag_player', context=context)      # e.g. a bag replayed
    player.create_publisher(JointState, '/robot/joint_states', 10)
    executor.add_node(player)
    try:
        probe.spin_until(lambda: 'multiple_joint_state_publishers' in probe.last_faults(),
                         10.0, 'the fault multiple_joint_state_publishers', probe.publish)
        status = [s.message for s in probe.diagnostics
                  if 'multiple_joint_state_publishers' in s.message][-1]
        assert '/bag_player' in status and '/probe' in status and 'one robot' in status
        assert node.loop.mode == 'paused'
        halted = time.monotonic()
        probe.spin(0.3, probe.publish)              # observed for 0.3 s: zero commands
        assert all(np.all(c == 0) for c in probe.commands_between(halted + MARGIN_S,
                                                                  time.monotonic()))
    finally:
        executor.remove_node(player)
        player.destroy_node()
    probe.spin_until(lambda: node.loop.mode == 'tracking' and not probe.last_faults(), 10.0,
                     'tracking again once one publisher remains', probe.publish)


def test_the_production_housekeeping_halts_beside_another_commander(ros):
    make, probe, context, executor = ros
    # as main() runs it: the graph check between the periods (QuietTasks), not on a timer
    node = ControllerNode(own_timer=False, context=context, parameter_overrides=[
        Parameter('controller', value='closed_form')])
    executor.add_node(node)
    assert [(period, callback.__name__) for period, callback in node.housekeeping] == [
        (0.5, '_publish_markers'), (0.5, '_check_other_commanders'),
        (0.5, '_check_joint_state_sources'), (0.1, '_feedback')]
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
        # until the graph check ran twice, for 1.5 s at most
        spin_periodic(executor, node.period_s, on_period,
                      lambda: tasks.runs[1] < 2 and len(periods) < 1.5 / node.period_s,
                      between=between)
    finally:
        executor.remove_node(node)
        node.destroy_node()
    assert tasks.runs[1] >= 2                            # every 0.5 s, from 0.5 s on
    refused = node.loop.start(time.monotonic())
    assert 'one controller per arm' in refused and '/controller_node' in refused


# --- the production period loop -----------------------------------------------------------

def test_the_production_period_loop_runs_or_counts_every_period(ros):
    _, probe, context, executor = ros
    # the node as main() builds it: no rclpy timer, the periods from spin_periodic (at
    # 200 Hz: 300 periods in 1.5 s)
    node = ControllerNode(own_timer=False, context=context, parameter_overrides=[
        Parameter('controller', value='closed_form'), Parameter('rate_hz', value=200.0)])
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
        probe.spin_until(lambda: len(probe.commands) >= len(periods), 5.0,
                         'a command of every period that ran')    # the last, on their way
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


def test_sigterm_makes_the_controller_send_a_zero_command_and_exit(ros):
    # the node's own process, as a launch file starts it; fresh joint states all along, so
    # no zero comes from the watchdog: the periods end and main() sends one zero command
    _, probe, context, executor = ros
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    node = subprocess.Popen([sys.executable, '-m', 'baxter_constrained_ctrl.nodes.'
                             'controller_node', '--ros-args', '-p', 'controller:=closed_form'],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        probe.spin_until(lambda: probe.moving_since(0), 60.0, 'the node moving the arm',
                         probe.publish)
        node.send_signal(signal.SIGTERM)
        signalled = time.monotonic()
        probe.spin_until(lambda: node.poll() is not None, 30.0, 'the node to exit on SIGTERM',
                         probe.publish)
        # its last command was acknowledged before it exited: here once spun in
        probe.spin_until(lambda: probe.commands[-1][0] > signalled
                         and not np.any(probe.commands[-1][1]), 5.0, 'its zero command')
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

def first_motion_s(commands, since=0.0):
    """Return when the first non-zero command at or after ``since`` arrived (None: none)."""
    return next((t for t, c in commands if t >= since and np.abs(c).max() > 0), None)


def first_half_second(commands):
    """Largest joint speed of each command in the first 0.5 s of motion."""
    start = first_motion_s(commands)
    return [np.abs(c).max() for t, c in commands if start <= t <= start + 0.5]


def test_mock_killed_and_restarted_the_controller_halts_until_start_no_jump(ros, campaign):
    make, probe, context, executor = ros
    # no self-motion ramp: with it the first command scales with the microseconds between
    # the start and the first period, and two starts cannot be compared to 1e-6
    node = make(controller='qp', joint_state_timeout=TIMEOUT_S, self_motion_ramp=0.0)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    probe.node.destroy_publisher(probe.state_pub)    # the mock is the one robot here

    def half_a_second_of_motion(since=0.0):
        start = first_motion_s(probe.commands, since)
        return start is not None and time.monotonic() > start + 0.5 + MARGIN_S
    mock = subprocess.Popen([sys.executable, '-m', 'baxter_constrained_ctrl.nodes.mock_baxter'],
                            env=env)
    try:
        probe.spin_until(half_a_second_of_motion, 60.0, '0.5 s of tracking the mock')
        # tracking (or paused by a stall of this loaded machine: it resumes by itself)
        assert node.loop.mode in ('tracking', 'paused')
        first_run = first_half_second(probe.commands)
        mock.send_signal(signal.SIGKILL)
        mock.wait()
        killed = time.monotonic()
        probe.spin_until(lambda: 'stale_input' in probe.faults() and len(probe.commands_between(
            killed + TIMEOUT_S + PERIOD_S + MARGIN_S, time.monotonic())) >= 10, 10.0,
            'stale_input and 10 commands after the kill')
        assert all(np.all(c == 0) for c in probe.commands_between(
            killed + TIMEOUT_S + PERIOD_S + MARGIN_S, time.monotonic()))
        mock = subprocess.Popen([sys.executable, '-m',
                                 'baxter_constrained_ctrl.nodes.mock_baxter'], env=env)
        # paused longer than resume_timeout: halted, no restart by itself
        probe.spin_until(lambda: node.loop.mode == 'idle' and node.loop.gate.latest is not None
                         and not node.loop.gate.is_stale(time.monotonic()), 60.0,
                         "the restarted mock's joint states, the controller halted")
        halted = time.monotonic()
        probe.spin(0.3)                             # an observation window: no command
        assert node.loop.mode == 'idle' and all(
            np.all(c == 0) for c in probe.commands_between(halted, time.monotonic()))
        # why, and what to do: paused past resume_timeout, or the restarted arm is away
        # from where the task stood
        reasons = ('resume_timeout', 'cannot resume')
        assert any('~/start' in s.message and any(r in s.message for r in reasons)
                   for s in probe.diagnostics)
        start = probe.node.create_client(Trigger, '/controller_node/start')
        # the killed mock's publisher stays in the graph until its participant's lease
        # runs out (Fast DDS, seconds): until then the controller refuses with two
        # publishers of the joint states, as it should; ask again until it is gone
        deadline = time.monotonic() + LEASE_WAIT_S
        while True:
            restarted = time.monotonic()
            answer = start.call_async(Trigger.Request())
            probe.spin_until(answer.done, 10.0, 'the answer of ~/start')
            message = answer.result().message
            if answer.result().success or 'nodes publish the joint states' not in message \
                    or time.monotonic() > deadline:
                break
            probe.spin(0.5)
        assert answer.result().success, message
        assert node.loop.mode == 'tracking'
        # the run asked for starts from the restarted mock's pose
        resumed_from = node.loop.trajectory.sample(0).position_m
        probe.spin_until(lambda: half_a_second_of_motion(restarted), 10.0,
                         '0.5 s of tracking the restarted mock')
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
    campaign('mock killed and restarted at another pose', 1, 'stale reported, halted until '
             '~/start, then from the new pose without a jump', f'stale_input, zeros, '
             f'~/start re-anchored at the new pose; first command {resumed[0]:.4f} rad/s as '
             f'at a fresh start ({first_run[0]:.4f})')
