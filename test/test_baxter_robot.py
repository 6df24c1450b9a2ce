"""
Baxter's own interface (runtime/baxter_robot.py): JointCommand, its timeout, rates, enabling.

First without ROS (`runtime.baxter_robot`, the loop's ``robot_disabled`` fault, the bag
types), then controller_node against mock_baxter as separate processes over DDS with
``command_type: baxter_joint_command``: one scripted run (disabled, enabled, e-stopped,
restarted, stopped, SIGTERM), observed by a probe node, then checked piece by piece. The
demo with this command type is in test_demo.py.
"""

import os
from pathlib import Path
import random
import signal
import time

from baxter_constrained_ctrl.bagtools.bagio import TYPESTORE
from baxter_constrained_ctrl.errors import InvalidInput
from baxter_constrained_ctrl.model.kinematics import ARM_JOINTS
from baxter_constrained_ctrl.nodes.processes import start_node, stop_node
from baxter_constrained_ctrl.params import load_config
from baxter_constrained_ctrl.runtime import baxter_robot
from baxter_constrained_ctrl.runtime.baxter_robot import (
    AssemblyStatus, joint_state_rate_for, RobotStateMonitor, values_by_name)
from baxter_constrained_ctrl.runtime.control_loop import ControlLoop
from baxter_core_msgs.msg import AssemblyState, JointCommand
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from helpers import THETA0
import numpy as np
import pytest
from rcl_interfaces.srv import SetParameters
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.serialization import serialize_message
from ros_probe import spin_until
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, UInt16
from std_srvs.srv import Trigger
import yaml

READY = AssemblyStatus(enabled=True, stopped=False, error=False, estop_button=0,
                       estop_source=0)
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
COMMANDS = '/robot/limb/right/joint_command'
TIMEOUT_S = 0.3                  # the controller's baxter_command_timeout in the run
IN_FLIGHT_S = 0.1                # commands published before a change may still arrive


# --- without ROS -------------------------------------------------------------------------
def test_the_robot_is_ready_only_on_a_fresh_enabled_unstopped_state():
    monitor = RobotStateMonitor(max_age_s=1.0)
    assert monitor.check(0.0) == (False, 'no robot state received yet')
    monitor.on_state(READY, 10.0)
    assert monitor.check(10.5) == (True, '')
    assert monitor.check(11.5) == (False, 'robot state is 1.50 s old (> 1 s)')
    for change, reason in [
            ({'enabled': False}, 'robot disabled (enable it: enable_robot.py -e)'),
            ({'error': True}, 'robot reports an error'),
            ({'stopped': True, 'estop_source': 3},
             'robot stopped (e-stop asserted, source: joint fault)'),
            ({'estop_button': 1}, 'e-stop button pressed')]:
        monitor.on_state(READY._replace(**change), 20.0)
        assert monitor.check(20.0) == (False, reason)
    e_stopped = READY._replace(enabled=False, stopped=True, estop_button=1, estop_source=1)
    monitor.on_state(e_stopped, 30.0)
    assert monitor.check(31.5) == (False, 'robot state is 1.50 s old (> 1 s); e-stop button '
                                   'pressed; robot stopped (e-stop asserted, source: user); '
                                   'robot disabled (enable it: enable_robot.py -e)')


def test_the_constants_are_rethinks():
    assert (baxter_robot.ESTOP_BUTTON_UNPRESSED, baxter_robot.ESTOP_BUTTON_PRESSED,
            baxter_robot.ESTOP_BUTTON_UNKNOWN, baxter_robot.ESTOP_BUTTON_RELEASED) == (
        AssemblyState.ESTOP_BUTTON_UNPRESSED, AssemblyState.ESTOP_BUTTON_PRESSED,
        AssemblyState.ESTOP_BUTTON_UNKNOWN, AssemblyState.ESTOP_BUTTON_RELEASED)
    assert sorted(baxter_robot.ESTOP_SOURCES) == [
        AssemblyState.ESTOP_SOURCE_NONE, AssemblyState.ESTOP_SOURCE_USER,
        AssemblyState.ESTOP_SOURCE_UNKNOWN, AssemblyState.ESTOP_SOURCE_FAULT,
        AssemblyState.ESTOP_SOURCE_BRAIN]
    # the bag typestore's copies read what rclpy writes
    command = JointCommand(mode=2, command=[0.5, -1.0], names=['right_s0', 'right_s1'])
    read = TYPESTORE.deserialize_cdr(serialize_message(command),
                                     'baxter_core_msgs/msg/JointCommand')
    assert (read.mode, read.command.tolist(), read.names) == (2, [0.5, -1.0], command.names)
    assert read.VELOCITY_MODE == JointCommand.VELOCITY_MODE
    state = AssemblyState(ready=True, enabled=True, stopped=False, error=True,
                          estop_button=3, estop_source=4)
    read = TYPESTORE.deserialize_cdr(serialize_message(state),
                                     'baxter_core_msgs/msg/AssemblyState')
    assert (read.ready, read.enabled, read.stopped, read.error, read.estop_button,
            read.estop_source) == (True, True, False, True, 3, 4)


def test_the_joint_state_rate_is_raised_above_100_hz_only():
    assert joint_state_rate_for(100.0) is None and joint_state_rate_for(50.0) is None
    assert joint_state_rate_for(200.0) == 200 and joint_state_rate_for(499.5) == 500
    assert joint_state_rate_for(2000.0) == 1000


def test_values_are_mapped_by_name_in_any_order():
    names = random.Random(3).sample(list(ARM_JOINTS), 7)
    values = [float(ARM_JOINTS.index(n)) for n in names]
    np.testing.assert_array_equal(values_by_name(names, values, ARM_JOINTS), np.arange(7.0))
    for names_, values_, message in [
            (names, values[:6], '7 names but 6 values'),
            (names[:6] + names[:1], values, r"duplicate joint names \['"),
            (names[:6], values[:6], r"missing \['"),
            (names[:6] + ['left_s0'], values, r"not of this arm: \['left_s0'\]")]:
        with pytest.raises(InvalidInput, match=message):
            values_by_name(names_, values_, ARM_JOINTS)


def test_the_loop_refuses_to_track_until_the_robot_is_ready():
    loop = ControlLoop(load_config(None, {'controller': 'closed_form'}))
    names, q = list(ARM_JOINTS), THETA0.tolist()
    loop.set_robot_ready(False, 'robot disabled')
    loop.on_joint_state(names, q, 1, 0.0)
    output = loop.step(0.01)
    assert output.mode == 'idle' and [f.name for f in output.faults] == ['robot_disabled']
    assert output.faults[0].message == 'robot disabled'
    np.testing.assert_array_equal(output.theta_dot, 0.0)
    assert loop.start(0.01) == 'robot not ready: robot disabled'
    loop.set_robot_ready(True)
    assert loop.step(0.02).mode == 'tracking'     # autostart, once ready
    loop.set_robot_ready(False, 'e-stop button pressed')
    output = loop.step(0.03)
    assert output.mode == 'idle' and np.all(output.theta_dot == 0.0)
    loop.set_robot_ready(True)
    assert loop.step(0.04).mode == 'idle'         # after a disable: only by ~/start
    assert loop.start(0.04) == '' and loop.step(0.05).mode == 'tracking'


# --- controller_node against mock_baxter over DDS ----------------------------------------
class Probe:
    """Records what both nodes publish; calls their services and parameters."""

    def __init__(self):
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context, args=[])
        self.node = rclpy.create_node('baxter_probe', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.commands, self.states, self.diagnostics = [], [], []
        self.timeouts, self.rates = [], []
        sub = self.node.create_subscription
        sub(JointCommand, COMMANDS, lambda m: self.commands.append((time.monotonic(), m)), 1000)
        sub(JointState, '/robot/joint_states',
            lambda m: self.states.append((time.monotonic(), m)), 1000)
        sub(DiagnosticArray, '/diagnostics',
            lambda m: self.diagnostics.extend((time.monotonic(), s) for s in m.status), 100)
        sub(Float64, '/robot/limb/right/joint_command_timeout',
            lambda m: self.timeouts.append(m.data), LATCHED)
        sub(UInt16, '/robot/joint_state_publish_rate', lambda m: self.rates.append(m.data),
            LATCHED)
        self.command_pub = None        # created once the controller is gone (mock_alone):
        # a second publisher on the command topic halts the controller (one per arm)
        self.timeout_pub = self.node.create_publisher(
            Float64, '/robot/limb/right/joint_command_timeout', LATCHED)
        self.mock_parameters = self.node.create_client(SetParameters,
                                                       '/mock_baxter/set_parameters')

    def spin(self, seconds, publish=None, rate_hz=50.0):
        end = time.monotonic() + seconds
        next_publish = time.monotonic()
        while time.monotonic() < end:
            if publish is not None and time.monotonic() >= next_publish:
                publish()
                next_publish += 1.0 / rate_hz
            self.executor.spin_once(timeout_sec=0.005)

    def spin_until(self, condition, timeout_s, what):
        return spin_until(self.executor, condition, timeout_s, what)

    def call(self, client, request, timeout_s=10.0):
        assert client.wait_for_service(timeout_sec=timeout_s), f'no {client.srv_name}'
        future = client.call_async(request)
        self.spin_until(future.done, timeout_s, f'answer of {client.srv_name}')
        return future.result()

    def trigger(self, name):
        return self.call(self.node.create_client(Trigger, f'/controller_node/{name}'),
                         Trigger.Request())

    def set_mock(self, **values):
        request = SetParameters.Request(parameters=[
            Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
        assert all(r.successful for r in self.call(self.mock_parameters, request).results)

    def last(self, key):
        """Return the controller's latest diagnostic value ``key`` ('' before any)."""
        values = [v.value for _, s in self.diagnostics for v in s.values if v.key == key]
        return values[-1] if values else ''

    def commands_between(self, start, end=float('inf')):
        return [m for t, m in self.commands if start <= t <= end]

    def joint_state_rate(self, seconds=1.0):
        """
        Return the mock's joint-state rate [Hz] over ``seconds``.

        One over the median interval of their stamps, on the mock's own clock: a count of
        arrivals in the window was 127 Hz for 200 once, this process being starved.
        """
        start = time.monotonic()
        self.spin(seconds)
        stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
                  for t, m in self.states if t >= start]
        assert len(stamps) >= 10, f'{len(stamps)} joint states in {seconds} s'
        return 1.0 / float(np.median(np.diff(stamps)))

    def arm_velocity(self):
        """Return the arm's velocities [rad/s] in the latest joint state (ARM_JOINTS order)."""
        msg = self.states[-1][1]
        velocity = dict(zip(msg.name, msg.velocity))
        return np.array([velocity[j] for j in ARM_JOINTS])

    def close(self):
        self.node.destroy_node()
        self.executor.shutdown()
        rclpy.shutdown(context=self.context)


def write_parameters(directory: Path) -> Path:
    path = directory / 'baxter_run.yaml'
    path.write_text(yaml.safe_dump({
        'controller_node': {'ros__parameters': {
            'command_type': 'baxter_joint_command', 'rate_hz': 200.0, 'controller': 'qp',
            'baxter_command_timeout': TIMEOUT_S, 'duration': 60.0, 'autostart': False}},
        'mock_baxter': {'ros__parameters': {
            'command_type': 'baxter_joint_command', 'robot_enabled': False}}}))
    return path


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    """Script one run and return what was seen, by phase (times are monotonic [s])."""
    seen = {}
    probe = Probe()
    params = write_parameters(tmp_path_factory.mktemp('baxter'))
    env = dict(os.environ)
    mock = start_node('mock_baxter', params, env)
    controller = start_node('controller_node', params, env)
    try:
        # disabled: zero commands, robot_disabled, ~/start refused
        probe.spin_until(lambda: probe.last('faults') == 'robot_disabled' and 'robot disabled'
                         in probe.diagnostics[-1][1].message and probe.commands and probe.rates,
                         30.0, 'robot_disabled (the mock says disabled) and commands')
        t0 = time.monotonic()
        seen['disabled_start'] = probe.trigger('start')
        probe.spin(0.5)                        # observed for 0.5 s: disabled, still
        seen['disabled'] = probe.commands_between(t0)
        seen['disabled_diagnostics'] = [s for t, s in probe.diagnostics if t >= t0]
        seen['first_timeouts'] = list(probe.timeouts)
        # enabled: ~/start starts tracking, at 200 Hz joint states
        probe.set_mock(robot_enabled=True)
        probe.spin_until(lambda: probe.last('faults') == '', 5.0, 'the robot ready')
        seen['enabled_start'] = probe.trigger('start')
        t1 = probe.spin_until(lambda: probe.last('mode') == 'tracking', 5.0, 'tracking')
        seen['raised_rate_hz'] = probe.joint_state_rate(1.0)
        seen['tracking'] = probe.commands_between(t1 + IN_FLIGHT_S)
        seen['moving_velocity'] = probe.arm_velocity()
        # e-stopped: halted with the reason; released: idle until ~/start
        probe.set_mock(estop=True)
        t2 = probe.spin_until(lambda: 'robot_disabled' in probe.last('faults'), 5.0,
                              'robot_disabled after the e-stop')
        seen['estop_message'] = probe.diagnostics[-1][1].message
        probe.spin(0.5)                        # observed for 0.5 s: halted
        seen['estopped'] = probe.commands_between(t2 + IN_FLIGHT_S)
        seen['estopped_velocity'] = probe.arm_velocity()
        probe.set_mock(estop=False)
        t3 = probe.spin_until(lambda: probe.last('faults') == '', 5.0, 'release')
        probe.spin(0.5)                        # observed for 0.5 s: idle until ~/start
        seen['released_modes'] = [v.value for t, s in probe.diagnostics if t >= t3
                                  for v in s.values if v.key == 'mode']
        # ~/start, ~/stop
        seen['restart'] = probe.trigger('start')
        t_again = probe.spin_until(lambda: probe.last('mode') == 'tracking', 5.0,
                                   'tracking again')
        probe.spin_until(lambda: any(np.any(m.command) for m in probe.commands_between(t_again)),
                         5.0, 'motion after the restart')
        seen['stop'] = probe.trigger('stop')
        t4 = time.monotonic()
        probe.spin(0.5)                        # observed for 0.5 s: stopped
        seen['stopped'] = probe.commands_between(t4 + IN_FLIGHT_S)
        # tracking again, then SIGTERM: a last zero, the 100 Hz joint states back
        seen['last_start'] = probe.trigger('start')
        t5 = time.monotonic()
        probe.spin_until(lambda: any(np.any(m.command) for m in probe.commands_between(t5)),
                         5.0, 'motion after the last ~/start')
        seen['before_sigterm'] = probe.commands_between(t5)
        controller.send_signal(signal.SIGTERM)
        signalled = time.monotonic()
        # spun meanwhile: no backlog of joint states to count in the rate measured next
        probe.spin_until(lambda: controller.poll() is not None, 10.0,
                         'the controller to exit on SIGTERM')
        seen['sigterm_status'] = controller.returncode
        # both acknowledged before the controller exited: here once spun in
        probe.spin_until(lambda: probe.commands[-1][0] > signalled
                         and not np.any(probe.commands[-1][1].command), 5.0,
                         'the zero command sent on SIGTERM')
        probe.spin_until(lambda: probe.rates[-1] == 100, 5.0,
                         'the joint-state rate of 100 Hz sent on SIGTERM')
        seen['after_sigterm'] = probe.commands[-1][1]
        seen['rates'], seen['timeouts'] = list(probe.rates), list(probe.timeouts)
        seen['restored_rate_hz'] = probe.joint_state_rate(1.0)
        # the mock alone: names in any order, the timeout it is given, modes it refuses
        seen.update(mock_alone(probe))
    finally:
        stop_node(controller)
        stop_node(mock)
        probe.close()
    return seen


def mock_alone(probe):
    """Command the mock from the probe: shuffled names, a 1 s timeout, position mode."""
    seen = {}
    names = random.Random(7).sample(list(ARM_JOINTS), 7)
    wanted = np.array([0.01, -0.02, 0.03, -0.04, 0.05, -0.06, 0.07])   # in ARM_JOINTS order
    command = JointCommand(mode=JointCommand.VELOCITY_MODE, names=names,
                           command=[float(wanted[ARM_JOINTS.index(n)]) for n in names])
    probe.command_pub = probe.node.create_publisher(JointCommand, COMMANDS, 10)
    probe.spin_until(lambda: probe.command_pub.get_subscription_count() > 0, 10.0,
                     "the mock's command subscription")
    probe.timeout_pub.publish(Float64(data=1.0))   # latched: the mock takes it once matched
    probe.spin_until(lambda: probe.timeout_pub.get_subscription_count() > 1, 10.0,
                     "the mock's subscription to the command timeout")   # (and the probe's)
    probe.spin(0.5, publish=lambda: probe.command_pub.publish(command))   # the stimulus
    seen['mapped_velocity'], seen['wanted_velocity'] = probe.arm_velocity(), wanted
    last = time.monotonic()
    probe.spin(0.5)                                # observed: still moving at 0.5 s
    seen['velocity_at_0_5_s'] = probe.arm_velocity()
    probe.spin_until(lambda: not np.any(probe.arm_velocity()), 3.0, 'hold after the timeout')
    seen['held_after_s'] = time.monotonic() - last
    position = JointCommand(mode=JointCommand.POSITION_MODE, names=list(ARM_JOINTS),
                            command=THETA0.tolist())
    probe.spin(0.5, publish=lambda: probe.command_pub.publish(position))   # the stimulus
    seen['position_mode_velocity'] = probe.arm_velocity()
    return seen


def test_commands_are_velocity_mode_joint_commands_of_the_seven_joints(run):
    for msg in run['disabled'] + run['tracking']:
        assert msg.mode == JointCommand.VELOCITY_MODE == 2
        assert list(msg.names) == list(ARM_JOINTS) and len(msg.command) == 7
    assert max(np.abs(m.command).max() for m in run['tracking']) > 0


def test_the_command_timeout_parameter_is_published(run):
    assert run['first_timeouts'] and set(run['timeouts']) == {TIMEOUT_S}
    assert len(run['timeouts']) >= 3            # latched at start, then again every second


def test_tracking_is_refused_while_disabled_and_starts_once_enabled(run):
    assert not run['disabled_start'].success
    assert run['disabled_start'].message == ('robot not ready: robot disabled (enable it: '
                                             'enable_robot.py -e)')
    assert all(not np.any(m.command) for m in run['disabled'])
    statuses = run['disabled_diagnostics']
    assert statuses and all(s.level == DiagnosticStatus.ERROR for s in statuses)
    assert 'robot_disabled: robot disabled' in statuses[-1].message
    assert run['enabled_start'].success
    assert any(np.any(m.command) for m in run['tracking']) and np.any(run['moving_velocity'])


def test_the_e_stop_halts_with_the_reason_and_release_needs_start(run):
    assert 'e-stop button pressed' in run['estop_message']
    assert run['estopped'] and all(not np.any(m.command) for m in run['estopped'])
    assert not np.any(run['estopped_velocity'])
    assert set(run['released_modes']) == {'idle'}
    assert run['restart'].success


def test_stop_and_sigterm_send_zero(run):
    assert run['stop'].success
    assert run['stopped'] and all(not np.any(m.command) for m in run['stopped'])
    assert run['last_start'].success
    assert any(np.any(m.command) for m in run['before_sigterm'])
    assert run['sigterm_status'] == 0
    assert run['after_sigterm'].mode == 2 and not np.any(run['after_sigterm'].command)


def test_the_joint_state_rate_is_raised_and_restored(run):
    assert run['rates'][0] == 200 and run['rates'][-1] == 100
    assert 160.0 <= run['raised_rate_hz'] <= 240.0
    assert 80.0 <= run['restored_rate_hz'] <= 120.0


def test_the_mock_maps_names_honours_the_timeout_and_refuses_position_mode(run):
    np.testing.assert_allclose(run['mapped_velocity'], run['wanted_velocity'])
    # the published 1 s timeout, not the 0.2 s default nor the controller's 0.3 s
    np.testing.assert_allclose(run['velocity_at_0_5_s'], run['wanted_velocity'])
    assert 0.9 <= run['held_after_s'] <= 1.5
    assert not np.any(run['position_mode_velocity'])


def test_after_lost_joint_states_and_an_e_stop_only_start_moves_the_arm_again(tmp_path):
    # autostart on: the joint states stop for 0.3 s (the task pauses), the e-stop is
    # pressed, the states come back, the e-stop is released and the robot enabled again:
    # the controller stays idle, sending zeros, until ~/start
    path = tmp_path / 'autostart.yaml'
    path.write_text(yaml.safe_dump({
        'controller_node': {'ros__parameters': {
            'command_type': 'baxter_joint_command', 'controller': 'qp', 'autostart': True}},
        'mock_baxter': {'ros__parameters': {'command_type': 'baxter_joint_command'}}}))
    probe = Probe()
    env = dict(os.environ)
    mock = start_node('mock_baxter', path, env)
    controller = start_node('controller_node', path, env)
    try:
        probe.spin_until(lambda: probe.last('mode') == 'tracking' and any(
            np.any(m.command) for _, m in probe.commands), 60.0, 'tracking by autostart')
        os.kill(mock.pid, signal.SIGSTOP)
        time.sleep(0.3)                                  # the stimulus: no joint states
        os.kill(mock.pid, signal.SIGCONT)
        probe.set_mock(estop=True)
        probe.spin_until(lambda: 'robot_disabled' in probe.last('faults'), 10.0,
                         'robot_disabled after the e-stop')
        probe.set_mock(estop=False)
        released = probe.spin_until(lambda: probe.last('faults') == '', 10.0,
                                    'the e-stop released, the robot enabled')
        probe.spin(1.0)                                  # observed for 1 s: idle, zeros
        after = probe.commands_between(released + IN_FLIGHT_S)
        assert after and all(not np.any(m.command) for m in after)
        assert probe.last('mode') == 'idle'
        assert probe.trigger('start').success            # only this moves it again
        probe.spin_until(lambda: any(np.any(m.command) for m in probe.commands_between(
            time.monotonic() - 0.5)), 10.0, 'motion after ~/start')
    finally:
        for child in (controller, mock):
            stop_node(child)
        probe.close()
