"""Start the package's nodes as separate processes (as a launch file would) and stop them."""

from __future__ import annotations

from pathlib import Path
import signal
import subprocess
import sys

NODES = ('mock_baxter', 'controller_node')
STOP_TIMEOUT_S = 10.0


def start_node(name: str, params: Path, env: dict) -> subprocess.Popen:
    """Start ``baxter_constrained_ctrl.nodes.<name>`` with a parameter file."""
    return subprocess.Popen([sys.executable, '-m', f'baxter_constrained_ctrl.nodes.{name}',
                             '--ros-args', '--params-file', str(params)], env=env)


def stop_node(child: subprocess.Popen) -> None:
    """SIGINT, as Ctrl-C (the controller sends its last zero command); SIGKILL after 10 s."""
    if child.poll() is None:
        child.send_signal(signal.SIGINT)
        try:
            child.wait(timeout=STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
