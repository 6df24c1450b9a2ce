"""
Reliability: under bad input, faults and limits the controller never sends an unsafe command.

Each test is a scenario against the real nodes (over rclpy, or as processes) or the core,
asserts the required behaviour, and records a row of the README's reliability table
(`campaign` fixture; the table of the last run is written to out/reliability.md).
"""

import math
import os
import signal
import subprocess
import sys
import time

from baxter_constrained_ctrl.errors import SingularConfiguration
from baxter_constrained_ctrl.factory import build_constrained_arm, build_controller, \
    build_trajectory
from baxter_constrained_ctrl.params import load_config
from baxter_constrained_ctrl.runtime.control_loop import ControlLoop
from baxter_constrained_ctrl.runtime.mock_arm import BAXTER_JOINTS, MockArm
from builtin_interfaces.msg import Time
from helpers import THETA0
from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from ros_probe import ARM
from sensor_msgs.msg import JointState

TIMEOUT_S = 0.1
PERIOD_S = 0.01
MARGIN_S = 0.03          # DDS delivery and executor scheduling on a loaded 2-core machine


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


def closed_loop(config, seconds, start_q=THETA0, control_hz=100.0, mock_hz=1000.0):
    """Run a ControlLoop against a MockArm on a simulated clock; return loop, mock, log."""
    loop = ControlLoop(config)
    mock = MockArm(loop.system.arm, np.array(start_q))
    log = []
    dt = 1.0 / mock_hz
    steps_per_period = int(round(mock_hz / control_hz))
    for i in range(int(seconds * mock_hz)):
        now = i * dt
        if i % steps_per_period == 0:
            loop.on_joint_state(ARM, mock.q.tolist(), int(now * 1e9), now)
            out = loop.step(now)
            mock.command(out.theta_dot, now)
            log.append(out)
        mock.integrate(now, dt)
    return loop, mock, log


def test_a_trajectory_into_a_joint_limit_is_scaled_before_the_limit(campaign):
    # alpha = 0 with raw scaling drives e0 into its 3.02 rad limit after ~5 s (paper setup)
    config = load_config(None, {'controller': 'qp', 'alpha': 0.0, 'scaling': 'raw',
                                'duration': 12.0, 'delay_compensation': False,
                                'constraint_anchor': 'body', 'self_motion_speed': 0.0})
    loop, mock, log = closed_loop(config, 12.0)
    arm = loop.system.arm
    assert mock.angle_clamps == 0                          # the mock never had to clamp
    assert np.all(mock.q <= arm.upper_limits_rad) and np.all(mock.q >= arm.lower_limits_rad)
    near = [o for o in log if any(f.name == 'near_joint_limit' for f in o.faults)]
    assert near and 'right_e0' in near[0].faults[-1].message
    assert max(np.abs(o.theta_dot).max() for o in log) <= 1.0 + 1e-9
    campaign('trajectory driving e0 into its angle limit (QP, alpha 0)', 1,
             'scaled or halted before the limit, diagnostics say which',
             f'no clamp in the mock, e0 max {mock.q[2]:.4f} <= 3.02 rad, "near_joint_limit" '
             f'({len(near)} periods) naming right_e0')


def test_near_a_singularity_the_controller_halts_and_says_so(campaign):
    # sigma_min(J_C) is 0.027 m at theta(0): a threshold above it puts the start 'near'
    config = load_config(None, {'controller': 'closed_form', 'singular_sigma_min': 0.03})
    loop, mock, log = closed_loop(config, 1.0)
    assert all(np.all(o.theta_dot == 0) for o in log)
    # autostart refuses to start where the controller could only halt, and says why
    reasons = {f.message for o in log for f in o.faults if f.name == 'start_failed'}
    assert reasons and all('smallest singular value of J_C / J_er' in r for r in reasons)
    assert loop.mode == 'idle'
    np.testing.assert_allclose(mock.q, THETA0)
    campaign('pose near a singularity of J_C (sigma_min below the threshold)', 1,
             'halt, diagnostics say which', 'zero command every period, "start_failed: cannot '
             'start: smallest singular value of J_C / J_er …"')


def test_solver_trouble_falls_back_and_is_reported(campaign):
    config = load_config(None, {'controller': 'qp', 'qp_max_iter': 1, 'duration': 2.0})
    loop, mock, log = closed_loop(config, 2.0)
    fallbacks = [o for o in log if any(f.name == 'qp_fallback' for f in o.faults)]
    assert len(fallbacks) >= 150 and loop.fallbacks == len(fallbacks)
    assert max(np.abs(o.theta_dot).max() for o in log) <= 1.0 + 1e-9
    errors = [o.metrics['error_norm_mm'] for o in log if o.metrics]
    assert max(errors) < 5.0
    fast = load_config(None, {'controller': 'qp', 'duration': 2.0,
                              'figure8_period': 1.0, 'figure8_amplitude': [0.3, 0.3, 0.3]})
    _, _, fast_log = closed_loop(fast, 1.0)
    assert max(np.abs(o.theta_dot).max() for o in fast_log) <= 1.0 + 1e-9
    campaign('OSQP out of iterations (qp_max_iter 1)', len(log), 'fallback of section 6 '
             'counted and reported; speeds within limits',
             f'{len(fallbacks)} fallbacks counted, "qp_fallback" reported, max speed '
             f'{max(np.abs(o.theta_dot).max() for o in log):.2f} rad/s, error < 5 mm')
    campaign('trajectory that outruns the speed box (0.3 m at 1 s period)', len(fast_log),
             'speeds within limits', 'speed box held (slack absorbs the error bound)')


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
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not (states and moving(states[-1][1])):
            executor.spin_once(timeout_sec=0.01)
        assert states and moving(states[-1][1]), 'the arm never moved'
        processes[1].send_signal(signal.SIGKILL)
        killed = time.monotonic()
        end = killed + 1.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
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
        resumed_from = node.loop.trajectory.sample(0).position_m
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


def test_every_command_is_finite_within_limits_and_keeps_the_constraint(campaign):
    system = build_constrained_arm(load_config(None))
    arm = system.arm
    count = {'closed_form': 0, 'qp': 0}

    @settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(q=st.lists(st.floats(0.0, 1.0), min_size=7, max_size=7),
           amplitude=st.lists(st.floats(-0.1, 0.1), min_size=3, max_size=3),
           period=st.floats(2.0, 80.0), t=st.floats(0.0, 40.0),
           alpha=st.floats(0.0, 1.0), name=st.sampled_from(['closed_form', 'qp']))
    def every_command(q, amplitude, period, t, alpha, name):
        config = load_config(None, {'alpha': alpha, 'figure8_amplitude': amplitude,
                                    'figure8_period': period})
        q = arm.lower_limits_rad + np.array(q) * (arm.upper_limits_rad - arm.lower_limits_rad)
        try:
            evaluation = system.evaluate(q)
        except SingularConfiguration:
            return
        controller = build_controller(config, system, name)
        controller.start(evaluation, build_trajectory(config, evaluation.tool_position_m))
        command = controller.compute(evaluation, t).theta_dot
        assert np.all(np.isfinite(command))
        assert np.all(np.abs(command) <= arm.speed_limits_rad_s + 1e-12)
        assert np.abs(evaluation.constraint_velocity(command)).max() <= 1e-9
        count[name] += 1

    every_command()
    # hypothesis really exercised both controllers on non-singular poses
    assert count['closed_form'] >= 5 and count['qp'] >= 5, count
    campaign('random poses and figure-8s (hypothesis), both controllers',
             sum(count.values()), 'finite, within speed limits, constraint velocity '
             'H J_C theta_dot within 1e-9 m/s', 'held for every example '
             f"({count['closed_form']} closed-form, {count['qp']} QP)")
