"""Start the package's nodes as separate processes (as a launch file would) and stop them."""

from __future__ import annotations

import ctypes
from pathlib import Path
import signal
import subprocess
import sys

from ..interface import CONTROLLER_NODE, MOCK_NODE

NODES = (MOCK_NODE, CONTROLLER_NODE)
"""The nodes of a run, in the order they start."""
STOP_TIMEOUT_S = 10.0


PR_SET_PDEATHSIG = 1
STDERR_FD = 2


def _die_with_parent() -> None:
    """In the child, before exec: SIGTERM when the parent dies, even by SIGKILL (Linux)."""
    if sys.platform.startswith('linux'):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)


def start_node(name: str, params: Path, env: dict) -> subprocess.Popen:
    """
    Start ``baxter_constrained_ctrl.nodes.<name>`` with a parameter file.

    The child gets SIGTERM when this process dies, however it dies: a controller must
    never go on commanding the arm after the demo that started it was killed (the
    controller answers SIGTERM with a zero command and exits). Its standard output goes
    to this process's standard error (file descriptor 2), with its log: this process's
    own output (``bench --node --json -``) stays its own.
    """
    return subprocess.Popen([sys.executable, '-m', f'baxter_constrained_ctrl.nodes.{name}',
                             '--ros-args', '--params-file', str(params)], env=env,
                            stdout=STDERR_FD, preexec_fn=_die_with_parent)


def stop_node(child: subprocess.Popen) -> None:
    """SIGINT, as Ctrl-C (the controller sends its last zero command); SIGKILL after 10 s."""
    if child.poll() is None:
        child.send_signal(signal.SIGINT)
        try:
            child.wait(timeout=STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
