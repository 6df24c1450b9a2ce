"""
``baxter_ctrl teleop`` in a real terminal: tmux runs it, sends keys, and shows the screen.

Each test has a tmux server of its own (``tmux -L <unique>``), killed in teardown. A test
subscriber on ``/controller_node/tool_velocity`` checks what the keys publish; no
controller runs (teleop warns that ``~/start_servo`` is missing and publishes anyway).
The shell in the pane records teleop's exit status and the terminal settings before and
after it: raw mode must be undone.
"""

import os
from pathlib import Path
import shlex
import shutil
import subprocess
import sys
import uuid

from baxter_constrained_ctrl.interface import private_name, TOOL_VELOCITY_TOPIC
from helpers import ROOT, wait_until
import pytest

pytestmark = pytest.mark.skipif(shutil.which('tmux') is None, reason='tmux is not installed')
TIMEOUT_S = 20.0
"""Teleop waits 5 s for ~/start_servo before it publishes."""


class Terminal:
    """A tmux pane running one shell command, on a tmux server of its own."""

    def __init__(self, command: str, directory: Path) -> None:
        self.socket, self.session = f'teleop-test-{uuid.uuid4().hex[:8]}', 'teleop'
        self.tmux('new-session', '-d', '-s', self.session, '-x', '160', '-y', '20', '-c',
                  str(directory), command)

    def tmux(self, *args: str) -> str:
        return subprocess.run(['tmux', '-L', self.socket, *args], capture_output=True,
                              text=True, timeout=10, check=True).stdout

    def keys(self, *keys: str) -> None:
        self.tmux('send-keys', '-t', self.session, *keys)

    def screen(self) -> str:
        return self.tmux('capture-pane', '-p', '-t', self.session)

    def kill(self) -> None:
        subprocess.run(['tmux', '-L', self.socket, 'kill-server'], capture_output=True,
                       timeout=10)


class Listener:
    """A node of its own that keeps every TwistStamped heard on the controller's topic."""

    def __init__(self) -> None:
        import rclpy
        from geometry_msgs.msg import TwistStamped
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        self.context = Context()
        rclpy.init(context=self.context, args=[])
        self.node = rclpy.create_node('teleop_test', context=self.context)
        self.heard = []
        self.node.create_subscription(TwistStamped, private_name(TOOL_VELOCITY_TOPIC),
                                      self.heard.append, 100)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin(self) -> None:
        self.executor.spin_once(timeout_sec=0.02)

    def last(self):
        t = self.heard[-1].twist.linear
        return (t.x, t.y, t.z)

    def close(self) -> None:
        import rclpy
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture
def teleop(tmp_path):
    """Start teleop in tmux; yield (terminal, listener, directory) once it publishes."""
    env = ' '.join(f'{k}={shlex.quote(os.environ[k])}' for k in (
        'ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE') if k in os.environ)
    path = shlex.quote(os.pathsep.join(filter(None, (str(ROOT), os.environ.get('PYTHONPATH')))))
    command = (f'stty -g > before; env {env} PYTHONPATH={path} {shlex.quote(sys.executable)} '
               '-m baxter_constrained_ctrl teleop --speed 0.02 --step 0.01; echo $? > status; '
               'stty -g > settings; mv settings after; sleep 60')     # 'after' whole or none
    listener = Listener()
    terminal = Terminal(command, tmp_path)
    try:
        wait_until(lambda: listener.heard, TIMEOUT_S, lambda: 'a TwistStamped from teleop; '
                   f'the screen:\n{terminal.screen()}', listener.spin)
        yield terminal, listener, tmp_path
    finally:
        terminal.kill()
        listener.close()


def pressed(terminal, listener, key, velocity):
    """Press ``key``; wait until the velocity heard is ``velocity`` [m/s]."""
    terminal.keys(key)
    wait_until(lambda: listener.last() == pytest.approx(velocity), 5.0,
               lambda: f'{velocity} after {key}, heard {listener.last()}; the screen:\n'
               f'{terminal.screen()}', listener.spin)


def test_the_keys_set_the_velocity_axis_by_axis_and_q_restores_the_terminal(teleop):
    terminal, listener, directory = teleop
    assert listener.last() == (0.0, 0.0, 0.0)                 # nothing pressed yet: zero
    message = listener.heard[-1]
    assert message.header.frame_id == 'right_arm_mount'
    assert message.twist.angular.x == message.twist.angular.y == message.twist.angular.z == 0
    screen = terminal.screen()
    assert 'WARNING: no /controller_node/start_servo within 5 s; publishing anyway' in screen
    assert 'Up/Down +x/-x' in screen
    pressed(terminal, listener, 'Up', (0.02, 0.0, 0.0))
    pressed(terminal, listener, 'Left', (0.0, 0.02, 0.0))      # another key replaces it
    pressed(terminal, listener, 'Right', (0.0, -0.02, 0.0))
    pressed(terminal, listener, 'Down', (-0.02, 0.0, 0.0))
    pressed(terminal, listener, 'PageUp', (0.0, 0.0, 0.02))
    pressed(terminal, listener, '+', (0.0, 0.0, 0.03))         # faster by --step
    pressed(terminal, listener, 'PageDown', (0.0, 0.0, -0.03))
    pressed(terminal, listener, 'Space', (0.0, 0.0, 0.0))
    pressed(terminal, listener, '-', (0.0, 0.0, 0.0))          # slower: still at rest
    pressed(terminal, listener, 'Up', (0.02, 0.0, 0.0))
    count = len(listener.heard)
    wait_until(lambda: len(listener.heard) >= count + 25, 5.0, '50 Hz', listener.spin)
    assert listener.last() == pytest.approx((0.02, 0.0, 0.0))  # held: no key release
    terminal.keys('q')
    ended_with_zero(terminal, listener, directory)
    assert 'teleop: stopped (zero velocity sent)' in terminal.screen()


def ended_with_zero(terminal, listener, directory):
    """Wait for teleop's end: status 0, the terminal as before, a zero velocity last."""
    wait_until(lambda: (directory / 'after').is_file(), 10.0,
               lambda: f'teleop to end; the screen:\n{terminal.screen()}', listener.spin)
    assert (directory / 'status').read_text().strip() == '0'
    assert (directory / 'after').read_text() == (directory / 'before').read_text()
    wait_until(lambda: listener.last() == (0.0, 0.0, 0.0), 3.0, 'the zero velocity',
               listener.spin)                      # sent (and acknowledged) before the end


def test_ctrl_c_sends_zero_and_ends_it_with_status_0(teleop):
    terminal, listener, directory = teleop
    pressed(terminal, listener, 'PageUp', (0.0, 0.0, 0.02))
    terminal.keys('C-c')
    ended_with_zero(terminal, listener, directory)


def test_teleop_refuses_to_start_without_a_terminal():
    done = subprocess.run([sys.executable, '-m', 'baxter_constrained_ctrl', 'teleop'],
                          stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=30)
    assert done.returncode == 2
    assert done.stderr.strip() == ('baxter_ctrl: error: teleop reads keys from a terminal, '
                                   'and stdin is not one: run it in a terminal')


@pytest.mark.parametrize('args, message', [
    (('--speed', '0'), 'expected 0 < --step <= --speed <= 0.5 m/s, got --step 0.005, --speed 0'),
    (('--speed', '2'), 'expected 0 < --step <= --speed <= 0.5 m/s, got --step 0.005, --speed 2'),
    (('--step', '0.1'), 'expected 0 < --step <= --speed <= 0.5 m/s, got --step 0.1, --speed '
     '0.01'),
])
def test_speeds_outside_their_range_are_refused(capsys, args, message):
    from helpers import cli_refuses
    cli_refuses(capsys, ['teleop', *args], message)
