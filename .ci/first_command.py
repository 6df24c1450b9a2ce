"""
Start an installed controller_node beside an installed mock_baxter; time its first command.

Both run as ``ros2 run`` would run them (``<prefix>/lib/baxter_constrained_ctrl/<exe>``
with the given Python), with the default configuration. The mock starts first; its time to
its first joint state (Python, rclpy, the package and DDS, no kernels) is the floor of this
machine. The controller starts once that state has arrived, so the two do not import side
by side. The time is measured from just before the controller's process starts to the
arrival of its first std_msgs/Float64MultiArray on the command topic, and printed with the
floor. Exit status 0 when the controller's log says its kernels were loaded from the cache,
none compiled, and its first command came within ``--limit`` seconds or, on a machine
slower than the one the limit was set on, within ``--floor-factor`` times the floor; 1
otherwise (the nodes' output is printed then). Both child
processes are stopped on every way out (SIGINT, then SIGKILL after a grace period); while
they run their process ids are in ``--pid-file``, for a caller to kill should this script
itself be killed.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import tempfile
import time

import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

PACKAGE = 'baxter_constrained_ctrl'
COMMAND_TOPIC = '/right_arm_velocity_controller/commands'
JOINT_STATE_TOPIC = '/robot/joint_states'
LOADED = re.compile(r'compiled kernels ready in [\d.]+ s: (\d+) loaded from the cache, '
                    r'(\d+) compiled')
"""The controller's account of its kernels (precompile.summary)."""
STOP_GRACE_S = 5.0
"""How long a node may take to exit after SIGINT before it is killed [s]."""


def _stop(children: list[subprocess.Popen]) -> None:
    """Stop the child processes: SIGINT, then SIGKILL to any still running after the grace."""
    for child in children:
        if child.poll() is None:
            child.send_signal(signal.SIGINT)
    deadline = time.monotonic() + STOP_GRACE_S
    for child in children:
        try:
            child.wait(max(deadline - time.monotonic(), 0.0))
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()


def _terminate(signum, frame) -> None:
    raise KeyboardInterrupt(signal.Signals(signum).name)


def main() -> int:
    """Run the nodes, wait for the first command, print the time, stop the nodes."""
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n\n')[0])
    parser.add_argument('--prefix', required=True, type=Path,
                        help='install/baxter_constrained_ctrl of a colcon workspace')
    parser.add_argument('--python', default=sys.executable, help='the Python to run them')
    parser.add_argument('--limit', type=float, default=5.0,
                        help='the first command must arrive within this [s]')
    parser.add_argument('--floor-factor', type=float, default=3.0,
                        help="or within this many times the mock's start to its first state")
    parser.add_argument('--timeout', type=float, default=180.0,
                        help='give up waiting after this [s]')
    parser.add_argument('--pid-file', type=Path,
                        help='the process ids of the running nodes, one a line')
    args = parser.parse_args()
    signal.signal(signal.SIGTERM, _terminate)
    signal.signal(signal.SIGHUP, _terminate)
    lib = args.prefix / 'lib' / PACKAGE
    site = sorted(args.prefix.glob('lib/python3*/site-packages'))
    missing = [exe for exe in ('mock_baxter', 'controller_node') if not (lib / exe).is_file()]
    if not site or missing:
        print(f'FAIL: no lib/python3*/site-packages or {", ".join(missing)} under {args.prefix}')
        return 1
    env = dict(os.environ, AMENT_PREFIX_PATH=str(args.prefix),
               PYTHONPATH=str(site[0]))
    logs = tempfile.TemporaryDirectory(prefix='first_command.')
    children: list[subprocess.Popen] = []
    arrived: list[float] = []
    rclpy.init()
    try:
        node = Node('first_command_probe')
        node.create_subscription(Float64MultiArray, COMMAND_TOPIC,
                                 lambda msg: arrived.append(time.monotonic()), 10)
        states: list[float] = []
        node.create_subscription(JointState, JOINT_STATE_TOPIC,
                                 lambda msg: states.append(time.monotonic()), 10)

        def start(exe: str) -> subprocess.Popen:
            with open(Path(logs.name) / f'{exe}.log', 'wb') as log:
                child = subprocess.Popen([args.python, str(lib / exe)], env=env, cwd='/',
                                         stdout=log, stderr=subprocess.STDOUT,
                                         start_new_session=True)
            children.append(child)
            if args.pid_file is not None:
                args.pid_file.write_text(''.join(f'{c.pid}\n' for c in children))
            return child

        def start_until(exe: str, heard: list[float]) -> tuple[subprocess.Popen, float]:
            """Start ``exe``; spin until ``heard`` fills, it exits or time is up; its start."""
            began = time.monotonic()
            child = start(exe)
            while not heard and time.monotonic() - began < args.timeout:
                rclpy.spin_once(node, timeout_sec=0.05)
                if child.poll() is not None:
                    break
            return child, began

        _, mock_started = start_until('mock_baxter', states)
        if not states:
            _stop(children)
            print(f'FAIL: no joint state from the installed mock_baxter on {JOINT_STATE_TOPIC}')
            print((Path(logs.name) / 'mock_baxter.log').read_text(errors='replace'))
            return 1
        floor = states[0] - mock_started
        controller, started = start_until('controller_node', arrived)
        exited = controller.poll()
        _stop(children)
        if not arrived:
            why = (f'none within {args.timeout:g} s' if exited is None
                   else f'it exited with status {exited}')
            print(f'FAIL: no command from the installed controller_node on {COMMAND_TOPIC}: '
                  f'{why}')
            ok = False
        else:
            elapsed = arrived[0] - started
            limit = max(args.limit, args.floor_factor * floor)
            log = (Path(logs.name) / 'controller_node.log').read_text(errors='replace')
            kernels = LOADED.search(log)
            compiled = None if kernels is None else int(kernels.group(2))
            ok = elapsed <= limit and compiled == 0
            print(f'{"ok" if ok else "FAIL"}: first command {elapsed:.2f} s after the '
                  f'installed controller_node started (limit {limit:.2f} s: {args.limit:g} '
                  f"s or {args.floor_factor:g} x the mock's {floor:.2f} s to its first "
                  f'state); kernels: '
                  + ('no account in its log' if kernels is None else kernels.group(0)))
        # the controller's own account of its start; the mock's too when it failed
        for exe in ('controller_node',) if ok else ('controller_node', 'mock_baxter'):
            text = (Path(logs.name) / f'{exe}.log').read_text(errors='replace')
            print(''.join(f'  {exe}| {line}\n' for line in text.splitlines()), end='')
        return 0 if ok else 1
    except KeyboardInterrupt as exc:
        print(f'FAIL: interrupted ({exc}); the nodes were stopped')
        return 130
    finally:
        _stop(children)
        if args.pid_file is not None:
            args.pid_file.unlink(missing_ok=True)
        rclpy.try_shutdown()
        logs.cleanup()


if __name__ == '__main__':
    sys.exit(main())
