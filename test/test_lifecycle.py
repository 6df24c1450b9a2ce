"""
nodes/lifecycle.py: how every node's ``main()`` runs and stops.

The stop's deadline, the parameter files read as the tools read them (misspelled node
names, keys given twice), a machine without HOME, --help into a closed pipe.
"""

import os
import signal
import subprocess
import sys
import time

from baxter_constrained_ctrl.nodes.lifecycle import NO_LOG_FILE, STOP_DEADLINE_S
from baxter_constrained_ctrl.nodes.parameters import parameter_files
from helpers import node_refuses, wait_until
import pytest


STUCK_SHUTDOWN = """
import time
from baxter_constrained_ctrl.nodes.lifecycle import init_without_signal_handlers, STOP_REQUESTED
init_without_signal_handlers([], interrupt_raises=False)
print('ready', flush=True)
while not STOP_REQUESTED.is_set():
    time.sleep(0.01)
time.sleep(120)                               # as an rclpy shutdown that hangs
"""


def test_a_node_whose_shutdown_hangs_exits_at_the_stop_deadline():
    node = subprocess.Popen([sys.executable, '-c', STUCK_SHUTDOWN], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=dict(os.environ))
    assert node.stdout.readline().strip() == 'ready'
    told = time.monotonic()
    node.send_signal(signal.SIGTERM)
    _, err = node.communicate(timeout=60)
    assert node.returncode == 1
    assert f'not stopped {STOP_DEADLINE_S:g} s after the stop request' in err
    assert time.monotonic() - told >= STOP_DEADLINE_S - 0.1      # not before it


# --- parameter files read as the tools read them -------------------------------------------

@pytest.mark.parametrize('node', ['controller_node', 'mock_baxter'])
def test_a_misspelled_node_name_in_a_parameter_file_stops_the_node(tmp_path, node):
    # ROS 2 would ignore the section, and the node would run on its defaults
    path = tmp_path / 'p.yaml'
    path.write_text('controler_node:\n  ros__parameters:\n    alpha: 0.9\n')
    node_refuses(node, ['--params-file', str(path)], f'{path}: unknown node name '
                 "'controler_node' at the top level; known: controller_node, /controller_node, "
                 'mock_baxter, /mock_baxter, /**', tmp_path)


def test_a_key_given_twice_stops_the_node_as_it_stops_the_tools(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_text('controller_node:\n  ros__parameters:\n    alpha: 0.5\n    alpha: 0.9\n')
    node_refuses('controller_node', ['--params-file', str(path)],
                 f"{path}: line 4, column 5: the key 'alpha' is given twice (first on line 3)",
                 tmp_path)


def test_a_file_ros_cannot_parse_is_refused_with_the_tools_reason_too(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_bytes(b'controller_node:\n  ros__parameters:\n    alpha: 0.5  # caf\xe9\n')
    node_refuses('mock_baxter', ['--params-file', str(path)], "Couldn't parse params file",
                 tmp_path)
    node_refuses('mock_baxter', ['--params-file', str(path)], f'(parameter file {path} is not '
                 'UTF-8: byte 0xe9 at line 3, column 22 (byte 57); save it as UTF-8)', tmp_path)


def test_the_parameter_files_are_found_in_the_ros_arguments():
    assert parameter_files(['prog', '--ros-args', '-p', 'a:=1', '--params-file', 'x.yaml',
                            '--log-level', 'info', '--', '--params-file', 'not.yaml',
                            '--ros-args', '--params-file', 'y.yaml']) == ['x.yaml', 'y.yaml']
    assert parameter_files(['prog', '--ros-args', '-p', '--params-file']) == []


# --- a machine without HOME, a closed pipe --------------------------------------------------

def test_without_home_a_node_runs_and_logs_to_the_console(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ('HOME', 'ROS_HOME', 'ROS_LOG_DIR')}
    log = tmp_path / 'mock.log'
    with open(log, 'w') as err:
        mock = subprocess.Popen([sys.executable, '-m',
                                 'baxter_constrained_ctrl.nodes.mock_baxter'], stderr=err, env=env)
    try:
        wait_until(lambda: mock.poll() is not None or 'mock Baxter at' in log.read_text(), 60.0,
                   lambda: 'the mock starting; it said:\n' + log.read_text()[-2000:])
    finally:
        mock.send_signal(signal.SIGINT)
        mock.wait(timeout=30)
    said = log.read_text()
    assert mock.returncode == 0, said
    assert NO_LOG_FILE in said and 'Traceback' not in said


def test_node_help_into_a_closed_pipe_ends_quietly():
    helped = subprocess.Popen([sys.executable, '-m', 'baxter_constrained_ctrl.nodes.'
                               'controller_node', '--help'], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, env=dict(os.environ))
    helped.stdout.close()                 # `| head -0`: the reader is gone before the output
    err = helped.stderr.read().decode()
    assert helped.wait(timeout=60) == 141, err
    assert 'Traceback' not in err and 'BrokenPipeError' not in err
