"""
``baxter_ctrl teleop``: the controller's ``~/tool_velocity`` driven from the keyboard.

It calls the controller's ``~/start_servo`` first (waiting up to `SERVICE_TIMEOUT_S`; it
warns and goes on without one), then publishes the velocity the keys set
(`keyboard.TeleopState`) as a geometry_msgs/TwistStamped in the base frame, linear part,
at `PUBLISH_RATE_HZ`, zero included. A terminal reports no key release: a key's velocity
holds until space or another key. ``q`` or Ctrl-C publish zero and end it; the terminal is
restored however it ends.
"""

from __future__ import annotations

import os
import select
import signal
import sys
import time
from typing import TextIO

from .keyboard import decode, MAPPING, raw_terminal, TeleopState
from ..errors import InvalidInput
from ..interface import (BASE_FRAME, CONTROLLER_NODE, private_name, START_SERVO_SERVICE,
                         TOOL_VELOCITY_TOPIC)

PUBLISH_RATE_HZ = 50.0
SERVICE_TIMEOUT_S = 5.0
"""How long to wait for ``~/start_servo`` and for its answer [s]."""
ZERO_REPEATS = 3
"""Zero velocities published at the end (one lost message must not keep the arm moving)."""
ZERO_ACK_TIMEOUT_S = 1.0
"""How long the end waits for the subscribers to acknowledge the zeros [s]."""


def _hang_up(signum, frame):
    raise KeyboardInterrupt(signal.Signals(signum).name)


def run_teleop(controller: str = CONTROLLER_NODE, speed_m_s: float = 0.01,
               step_m_s: float = 0.005, max_speed_m_s: float = 1.0, fd: int | None = None,
               out: TextIO = sys.stdout) -> int:
    """Run teleop on the terminal ``fd`` (stdin) until ``q``; return the exit status 0."""
    fd = sys.stdin.fileno() if fd is None else fd
    if not os.isatty(fd):
        raise InvalidInput('teleop reads keys from a terminal, and stdin is not one: run it '
                           'in a terminal')
    import rclpy
    from geometry_msgs.msg import TwistStamped
    from rclpy.duration import Duration
    from rclpy.signals import SignalHandlerOptions
    from .lifecycle import ros_arguments
    rclpy.init(args=ros_arguments([]), signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGHUP, _hang_up)       # the terminal closed: stop as on Ctrl-C
    node = rclpy.create_node('baxter_ctrl_teleop')
    topic = private_name(TOOL_VELOCITY_TOPIC, controller)
    publisher = node.create_publisher(TwistStamped, topic, 10)
    state = TeleopState(speed_m_s, step_m_s, max_speed_m_s)

    def publish() -> None:
        msg = TwistStamped()
        msg.header.stamp = node.get_clock().now().to_msg()
        msg.header.frame_id = BASE_FRAME
        msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z = (
            state.velocity_m_s.tolist())
        publisher.publish(msg)
    try:
        print(f'teleop: {_start_servo(node, controller)}', file=out, flush=True)
        print(f'teleop: publishing on {topic} at {PUBLISH_RATE_HZ:g} Hz ({BASE_FRAME})\n'
              f'{MAPPING}', file=out, flush=True)
        with raw_terminal(fd):
            _loop(fd, state, publish, out)
    finally:
        state.velocity_m_s[:] = 0.0
        for _ in range(ZERO_REPEATS):
            publish()
        # delivered before the node goes: a writer destroyed at once may drop its last data
        publisher.wait_for_all_acked(Duration(seconds=ZERO_ACK_TIMEOUT_S))
        print('\nteleop: stopped (zero velocity sent)', file=out, flush=True)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _start_servo(node, controller: str) -> str:
    """Call the controller's ``~/start_servo``; return what to print of it."""
    import rclpy
    from std_srvs.srv import Trigger
    name = private_name(START_SERVO_SERVICE, controller)
    client = node.create_client(Trigger, name)
    if not client.wait_for_service(timeout_sec=SERVICE_TIMEOUT_S):
        return (f'WARNING: no {name} within {SERVICE_TIMEOUT_S:g} s; publishing anyway (the '
                'controller follows the velocities only once servoing)')
    future = client.call_async(Trigger.Request())
    rclpy.spin_until_future_complete(node, future, timeout_sec=SERVICE_TIMEOUT_S)
    if not future.done():
        return f'WARNING: {name} did not answer within {SERVICE_TIMEOUT_S:g} s'
    answer = future.result()
    return f'{name}: {"" if answer.success else "refused: "}{answer.message}'


def _loop(fd: int, state: TeleopState, publish, out: TextIO) -> None:
    """Read keys and publish the velocity every period until ``q``."""
    period = 1.0 / PUBLISH_RATE_HZ
    due = time.monotonic()
    pending = b''
    shown = ''
    while not state.done:
        ready, _, _ = select.select([fd], [], [], max(due - time.monotonic(), 0.0))
        if ready:
            data = os.read(fd, 64)
            if not data:                      # the terminal went away
                state.press('quit')
            keys, pending = decode(pending + data)
            for key in keys:
                state.press(key)
        if state.status() != shown:
            shown = state.status()
            out.write(f'\r{shown}\x1b[K')
            out.flush()
        if time.monotonic() >= due:
            publish()
            due = max(due + period, time.monotonic() - period)


__all__ = ['PUBLISH_RATE_HZ', 'run_teleop']
