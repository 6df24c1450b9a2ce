"""
controller_node: the JointState command type, the production period loop, SIGTERM.

In-process tests use the ``ros`` fixture (own context, single-threaded executor, bounded
spins); the SIGTERM test runs the node as its own process, as a launch file would, with
the probe playing Baxter over DDS.
"""

import os
import signal
import subprocess
import sys
import time

from baxter_constrained_ctrl.factory import build_constrained_arm
from baxter_constrained_ctrl.nodes.controller_node import ControllerNode
from baxter_constrained_ctrl.nodes.mock_baxter import MockBaxter
from baxter_constrained_ctrl.nodes.periodic import QuietTasks, spin_periodic
from baxter_constrained_ctrl.params import load_config
from helpers import THETA0
import numpy as np
from rclpy.parameter import Parameter
from ros_probe import ARM
from sensor_msgs.msg import JointState


# The probe listens for Float64MultiArray on the default command topic, and one process
# cannot hold one topic with two types: the JointState commands go to a topic of their own.
JOINT_STATE_COMMANDS = '/test/joint_state_commands'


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


def test_the_mock_executes_joint_state_commands(ros):
    _, probe, context, executor = ros
    mock = MockBaxter(context=context, parameter_overrides=[
        Parameter('command_type', value='joint_state'),
        Parameter('command_topic', value=JOINT_STATE_COMMANDS)])
    executor.add_node(mock)
    publisher = probe.node.create_publisher(JointState, JOINT_STATE_COMMANDS, 10)
    names = list(reversed(ARM))                          # any order, by name
    velocity = {'right_s0': 0.1, 'right_w2': -0.2}
    try:
        probe.spin(0.3, lambda: publisher.publish(JointState(
            name=names, velocity=[velocity.get(n, 0.0) for n in names])))
    finally:
        executor.remove_node(mock)
        mock.destroy_node()
    np.testing.assert_allclose(mock.arm.velocity, [0.1, 0, 0, 0, 0, 0, -0.2])
    assert mock.arm.q[0] > THETA0[0] and mock.arm.q[6] < THETA0[6]
