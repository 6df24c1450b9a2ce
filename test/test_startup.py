"""nodes/startup.py: Ctrl-C in a node program's first second ends it in one line."""

import os
from pathlib import Path
import signal
import subprocess
import sys

from baxter_constrained_ctrl.nodes.startup import guard_node_program
from helpers import wait_until
import pytest

CONSOLE_SCRIPT = 'from baxter_constrained_ctrl.nodes.startup import {0}; raise SystemExit({0}())'


def importing_numpy(pid: int) -> bool:
    """Whether ``pid`` has loaded NumPy: the node's imports are under way, Python's are done."""
    try:
        return 'numpy' in Path(f'/proc/{pid}/maps').read_text()
    except OSError:
        return False


@pytest.mark.parametrize('node, command', [
    ('controller_node', ['-m', 'baxter_constrained_ctrl.nodes.controller_node']),
    ('mock_baxter', ['-m', 'baxter_constrained_ctrl.nodes.mock_baxter']),
    ('controller_node', ['-c', CONSOLE_SCRIPT.format('controller_node')]),
], ids=['python -m controller_node', 'python -m mock_baxter', 'console script'])
def test_ctrl_c_while_a_node_imports_ends_it_in_one_line(node, command):
    # as a terminal's Ctrl-C right after the start: Python is up, the imports (about a
    # second of rclpy, NumPy, Pinocchio, the kernels) are not done
    started = subprocess.Popen([sys.executable, *command], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, env=dict(os.environ),
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        wait_until(lambda: started.poll() is not None or importing_numpy(started.pid), 30.0,
                   'the node importing NumPy', poll_s=0.005)
    finally:
        started.send_signal(signal.SIGINT)
    _, err = started.communicate(timeout=60)
    assert started.returncode == 130, err
    assert err.strip() == f'{node}: interrupted while starting'


def test_only_a_node_program_gets_the_quiet_handler():
    before = signal.getsignal(signal.SIGINT)
    try:
        guard_node_program(['python', '-m', 'pytest', 'test'])
        assert signal.getsignal(signal.SIGINT) is before
        guard_node_program(['python', '-m', 'baxter_constrained_ctrl.nodes.recorder'])
        assert signal.getsignal(signal.SIGINT) is before
        signal.signal(signal.SIGINT, signal.default_int_handler)
        guard_node_program(['python', '-m', 'baxter_constrained_ctrl.nodes.mock_baxter'])
        assert signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, before)
