"""
``baxter_ctrl send-path``: a waypoints file as a FollowToolPath goal, as a user sends it.

mock_baxter and controller_node run as separate processes (`nodes.processes`, as the demo
starts them), idle until a task comes; ``baxter_ctrl send-path`` runs as a process of its
own against them: a short relative path succeeds and its result is printed and written, a
path too fast is rejected with the controller's reason, and a missing server ends it
quickly. The file's rows are checked before anything is sent.
"""

import json
import os
import subprocess
import sys
import time

from baxter_constrained_ctrl.errors import InvalidInput
from baxter_constrained_ctrl.nodes.processes import NODES, start_node, stop_node
from baxter_constrained_ctrl.nodes.send_path import goal_from_waypoints
from baxter_constrained_ctrl.params import two_node_parameters
from baxter_constrained_ctrl.resources import config_path
from helpers import wait_until
import numpy as np
import pytest
import yaml

SEND = [sys.executable, '-m', 'baxter_constrained_ctrl', 'send-path']
CONTROLLER_READY_S = 180.0
"""A first start may compile the kernels (about a minute on a loaded machine)."""


def send(*args, timeout=60):
    return subprocess.run([*SEND, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env=dict(os.environ))


@pytest.fixture(scope='module')
def controller(tmp_path_factory):
    """Start mock_baxter and controller_node (autostart off); yield once it serves goals."""
    import rclpy
    from rclpy.context import Context
    from diagnostic_msgs.msg import DiagnosticArray
    document, _ = two_node_parameters(config_path('controller'), {'autostart': False})
    params = tmp_path_factory.mktemp('send_path') / 'parameters.yaml'
    params.write_text(yaml.safe_dump(document))
    children = [start_node(name, params, dict(os.environ)) for name in NODES]
    context = Context()
    rclpy.init(context=context, args=[])
    node = rclpy.create_node('send_path_test', context=context)
    modes = []

    def heard(msg):
        for status in msg.status:
            values = {v.key: v.value for v in status.values}
            if status.name == 'controller_node: constrained controller':
                modes.append((values.get('mode'), values.get('faults')))
    node.create_subscription(DiagnosticArray, '/diagnostics', heard, 10)
    from rclpy.executors import SingleThreadedExecutor
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        wait_until(lambda: modes and modes[-1] == ('idle', ''), CONTROLLER_READY_S,
                   lambda: f'the controller idle without faults (heard {modes[-1:]})',
                   lambda: executor.spin_once(timeout_sec=0.05))
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    yield children
    for child in reversed(children):
        stop_node(child)


def test_a_short_relative_path_succeeds_and_its_result_is_printed_and_written(
        controller, tmp_path):
    path = tmp_path / 'path.csv'
    path.write_text('t,x,y,z\n0,0,0,0\n1.5,0,0,0.005\n3,0,0,0.01\n')   # a waypoints file
    out = tmp_path / 'result.json'
    done = send(path, '--relative', '--json', out)
    assert done.returncode == 0, done.stdout + done.stderr[-3000:]
    assert done.stdout.startswith('SUCCESSFUL'), done.stdout
    assert 'max |e|' in done.stdout and 'W_M = ' in done.stdout
    result = json.loads(out.read_text())
    assert result['accepted'] and result['code'] == 'SUCCESSFUL' and result['error_code'] == 0
    assert 0 < result['rms_error_mm'] <= result['max_error_mm'] < 5.0
    assert result['W_M'] > 0 and result['W_C'] > 0 and result['fallbacks'] >= 0
    assert '\r' not in done.stderr                  # no progress bar: stderr is no terminal


def test_json_on_stdout_is_the_document_only(controller, tmp_path):
    path = tmp_path / 'back.yaml'
    path.write_text('waypoints:\n  - {t: 1.0, position: [0.0, 0.0, -0.005]}\n')
    done = send(path, '--relative', '--json', '-')
    assert done.returncode == 0, done.stderr[-3000:]
    assert json.loads(done.stdout)['code'] == 'SUCCESSFUL'
    assert 'SUCCESSFUL' in done.stderr            # the reader's line went to stderr


def test_a_path_too_fast_is_rejected_with_the_controllers_reason(controller, tmp_path):
    path = tmp_path / 'fast.csv'
    path.write_text('0.1,0,0,0.1\n')                 # 10 cm in 0.1 s
    done = send(path, '--relative')
    assert done.returncode == 1, done.stdout + done.stderr[-3000:]
    assert done.stdout.startswith('goal rejected: INVALID_GOAL: the tool would move at'), \
        done.stdout
    assert 'max_tool_speed' in done.stdout


def test_no_server_ends_it_with_status_2_within_seconds(tmp_path):
    path = tmp_path / 'path.csv'
    path.write_text('1,0,0,0.01\n')
    start = time.monotonic()
    done = send(path, '--relative', '--node', 'no_such_controller', timeout=30)
    assert done.returncode == 2
    assert time.monotonic() - start < 15.0
    assert done.stderr.strip() == (
        'baxter_ctrl: error: no action server /no_such_controller/follow_tool_path within '
        '5 s: is the controller running, on this ROS_DOMAIN_ID?')


def test_a_row_at_t_0_is_refused_unless_it_is_where_a_relative_path_starts(tmp_path):
    path = tmp_path / 'path.csv'
    path.write_text('0,0,0,0\n1,0,0,0.01\n')
    done = send(path, timeout=30)                    # absolute: t = 0 is not "here"
    assert done.returncode == 2
    assert "waypoint 1 has t = 0 s: a goal's times must be > 0" in done.stderr


def test_the_goal_of_a_waypoints_table():
    goal = goal_from_waypoints(np.array([0.0, 1.0, 2.0]), np.array(
        [[0.0, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.0]]), relative=True,
        goal_tolerance_m=2e-4)
    np.testing.assert_array_equal(goal.times_s, [1.0, 2.0])
    assert goal.positions_m.shape == (2, 3) and np.isnan(goal.velocities_m_s).all()
    assert goal.relative and goal.frame == '' and goal.goal_tolerance_m == 2e-4


@pytest.mark.parametrize('times, positions, kwargs, message', [
    ([0.0, 1.0], [[0.0, 0.0, 0.01], [0.0, 0.0, 0.0]], {},
     "waypoint 1 has t = 0 s: a goal's times must be > 0"),
    ([0.0, 0.0], [[0.0, 0.0, 0.0], [0.0, 0.0, 0.01]], {},
     "waypoint 2 has t = 0 s: a goal's times must be > 0"),
    ([0.0], [[0.0, 0.0, 0.0]], {},
     'the file holds no waypoint after t = 0: a goal needs at least one'),
    ([1.0], [[0.0, 0.0, 0.0]], {'goal_time_tolerance_s': -1.0},
     '--goal-time-tolerance must be a finite number >= 0, got -1'),
    ([1.0], [[0.0, 0.0, 0.0]], {'path_tolerance_m': float('nan')},
     '--path-tolerance must be a finite number, got nan'),
])
def test_a_table_that_cannot_be_a_goal_is_refused(times, positions, kwargs, message):
    with pytest.raises(InvalidInput, match=message):
        goal_from_waypoints(np.array(times), np.array(positions), relative=True, **kwargs)
