"""nodes/lifecycle.py: how every node's ``main()`` runs and stops; here, the stop's deadline."""

import os
import signal
import subprocess
import sys
import time

from baxter_constrained_ctrl.nodes.lifecycle import STOP_DEADLINE_S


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
