"""
Bad input of the nodes (issue 17, the node half): refused at start-up in one line.

Each node runs as a real process, as a user starts it; it must exit with status 2 and
one line ``<node>: refusing to start: ...``, never a traceback, never running.
"""

import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from baxter_constrained_ctrl.bagtools.bagio import read_bag
from baxter_constrained_ctrl.errors import BagError
from baxter_constrained_ctrl.nodes.lifecycle import STOP_DEADLINE_S
from helpers import record_row
import pytest

NODE = {'controller_node': 'baxter_constrained_ctrl.nodes.controller_node',
        'mock_baxter': 'baxter_constrained_ctrl.nodes.mock_baxter'}


def command_line(pid: int) -> str:
    """Return the command line of ``pid``, '' if it is gone."""
    try:
        return Path(f'/proc/{pid}/cmdline').read_bytes().replace(b'\0', b' ').decode()
    except OSError:
        return ''


def recorded_span_s(bag: Path) -> float:
    """Return the span [s] of the joint states readable in ``bag`` while it is written."""
    stamps = []
    try:
        for m in read_bag(bag, ['/robot/joint_states']):
            stamps.append(m.timestamp_ns)
    except BagError:
        pass                                  # not closed: what is there so far
    return (stamps[-1] - stamps[0]) * 1e-9 if len(stamps) > 1 else 0.0


def running(pid: int) -> bool:
    """Whether ``pid`` is a live process (not gone, not a zombie)."""
    try:
        return Path(f'/proc/{pid}/stat').read_text().split()[2] != 'Z'
    except OSError:
        return False


def refused(node, args, message, tmp_path=None):
    done = subprocess.run([sys.executable, '-m', NODE[node], '--ros-args', *args],
                          capture_output=True, text=True, timeout=120, env=dict(os.environ))
    err = done.stderr.strip()
    assert done.returncode == 2, err
    assert f'{node}: refusing to start: ' in err and message in err, err
    assert 'Traceback' not in err and len(err.splitlines()) == 1, err
    shown = ' '.join(args).replace(str(tmp_path), '<tmp>') if tmp_path else ' '.join(args)
    record_row(f'`{node} --ros-args {shown[:60]}`', 1, 'exit 2, one line, nothing runs',
               f'exit 2: "{err.replace(str(tmp_path), "<tmp>") if tmp_path else err}"'[:150])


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
    refused('controller_node', args, message)


def test_controller_node_refuses_a_waypoints_file_of_random_bytes(tmp_path):
    path = tmp_path / 'random.csv'
    path.write_bytes(bytes(range(256)) * 4)
    refused('controller_node', ['-p', 'trajectory:=waypoints', '-p',
                                f'waypoints_file:={path}'], 'not a text file of waypoints',
            tmp_path)


def test_controller_node_refuses_invalid_yaml(tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text('controller_node: [\n')
    refused('controller_node', ['--params-file', str(path)], "Couldn't parse params file",
            tmp_path)


@pytest.mark.parametrize('args, message', [
    (['-p', 'executor:=bogus'], "executor must be one of events, single_threaded, got 'bogus'"),
    (['-p', 'command_type:=bogus'], 'command_type must be one of'),
    (['-p', 'publish_rat_hz:=200.0'], 'unknown parameter(s) publish_rat_hz for mock_baxter'),
    (['-p', 'initial_joint_positions:=[5.0,0.0,0.0,0.0,0.0,0.0,0.0]'],
     'initial joint positions outside the joint limits [rad]: right_s0 = 5 not in'),
])
def test_mock_refuses_bad_parameters(args, message):
    refused('mock_baxter', args, message)


def test_the_demo_s_nodes_die_with_it_even_by_sigkill(tmp_path):
    # the output goes to a file: a pipe nobody reads any more would fill and block the nodes
    log = tmp_path / 'demo.log'
    with open(log, 'w') as out:
        demo = subprocess.Popen([sys.executable, '-m', 'baxter_constrained_ctrl', 'demo',
                                 '--duration', '20', '--bag', str(tmp_path / 'bag')],
                                stdout=out, stderr=subprocess.STDOUT, env=dict(os.environ))
    pids = []
    deadline = time.monotonic() + 90
    while not pids:
        assert time.monotonic() < deadline, log.read_text()[-2000:]
        time.sleep(0.1)
        for line in log.read_text().splitlines():
            if 'started (pids' in line:
                pids = [int(p) for p in line.split('(pids ')[1].split(')')[0].split(', ')]
    assert len(pids) == 2
    # kill it once 2 s of joint states are in closed chunks (issue 17 item 14)
    deadline = time.monotonic() + 90
    while recorded_span_s(tmp_path / 'bag') < 2.0:
        assert time.monotonic() < deadline, 'the demo recorded nothing in 90 s'
        time.sleep(0.5)
    demo.send_signal(signal.SIGKILL)
    demo.wait()
    deadline = time.monotonic() + 15
    while time.monotonic() < deadline and any(running(p) for p in pids):
        time.sleep(0.1)
    alive = {p: command_line(p) for p in pids if running(p)}
    for p in alive:
        os.kill(p, signal.SIGKILL)
    assert alive == {}
    assert (tmp_path / 'bag' / 'parameters.yaml').is_file()       # no temporary directory
    # what was recorded up to the last half-second chunk is there to read
    states = []
    with pytest.raises(BagError, match='not closed|cut off'):
        for m in read_bag(tmp_path / 'bag', ['/robot/joint_states']):
            states.append(m.timestamp_ns)
    assert len(states) > 100 and (states[-1] - states[0]) * 1e-9 > 1.0
    record_row('demo killed with SIGKILL', 1, 'both nodes exit (parent-death signal), '
               'the bag readable', f'both nodes exited; {len(states)} joint states read '
               'back from the killed recording')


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


def test_the_demo_runs_with_joint_state_commands(tmp_path):
    # issue 17 item 6: it waited 33 s and named the wrong cause; the mock now takes the
    # controller's command type from the demo
    # (qp_time_limit 0: the live QP's wall-clock budget would turn a preemption of this
    # loaded machine into a fallback; that budget is tested in test_qp.py)
    done = subprocess.run([sys.executable, '-m', 'baxter_constrained_ctrl', 'demo',
                           '--duration', '3', '--set', 'command_type=joint_state', '--set',
                           'qp_time_limit=0', '--bag', str(tmp_path / 'bag')],
                          capture_output=True, text=True, timeout=120, env=dict(os.environ))
    assert done.returncode == 0, done.stderr[-2000:]
    summary = [line for line in done.stdout.splitlines() if not line.startswith('[')]
    assert any(line.startswith('run of 3.0 s') for line in summary), summary
    assert any('QP fallbacks 0' in line for line in summary), summary
    record_row('`baxter_ctrl demo --duration 3 --set command_type=joint_state`', 1,
               'runs, recorded, analysed', 'exit 0, "run of 3.0 s", commands as JointState')
