"""
A fake Baxter for node tests.

`Probe` publishes joint states (a shuffled full-Baxter set by default) of a kinematic arm
that moves by the commands it receives (from THETA0), and records the commands,
diagnostics and metrics the controller sends; the ``ros`` fixture of conftest.py
yields a factory of controller nodes, a probe, the context and a single-threaded executor
spun in bounded loops. `spin_until` spins an executor until a condition holds, with a
deadline: what a test waits for, it waits on.
"""

import random
import time

from baxter_constrained_ctrl.runtime.mock_arm import BAXTER_JOINTS
from diagnostic_msgs.msg import DiagnosticArray
from helpers import THETA0, wait_until
import numpy as np
import rclpy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

ARM = ['right_s0', 'right_s1', 'right_e0', 'right_e1', 'right_w0', 'right_w1', 'right_w2']


def spinner(executor, publish=None, rate_hz: float = 100.0, spin_s: float = 0.002):
    """Return one bounded step: ``publish()`` when due at ``rate_hz``, then ``spin_once``."""
    due = [time.monotonic()]

    def step():
        if publish is not None and time.monotonic() >= due[0]:
            publish()
            due[0] += 1.0 / rate_hz
        executor.spin_once(timeout_sec=spin_s)
    return step


def spin_until(executor, predicate, timeout: float, what='the condition', publish=None,
               rate_hz: float = 100.0) -> float:
    """
    Spin ``executor`` until ``predicate()`` is true; fail, naming ``what``, after ``timeout``.

    Calls ``publish()`` at ``rate_hz`` meanwhile if given; returns the monotonic time [s]
    at which the condition held (`helpers.wait_until`).
    """
    return wait_until(predicate, timeout, what, spinner(executor, publish, rate_hz))


class Probe:
    """A fake Baxter: publishes joint states, records what the controller sends."""

    def __init__(self, context, executor):
        self.node = rclpy.create_node('probe', context=context)
        executor.add_node(self.node)
        self.executor = executor
        self.state_pub = self.node.create_publisher(JointState, '/robot/joint_states', 10)
        self.commands, self.diagnostics, self.metrics = [], [], []
        self._q, self._q_at = np.array(THETA0, dtype=float), None   # the arm, and when
        self.node.create_subscription(Float64MultiArray, '/right_arm_velocity_controller/'
                                      'commands', self._on_command, 100)
        self.node.create_subscription(DiagnosticArray, '/diagnostics',
                                      lambda m: self.diagnostics.extend(m.status), 100)
        self.node.create_subscription(JointState, '/controller_node/metrics',
                                      lambda m: self.metrics.append(dict(
                                          zip(m.name, m.position))), 100)

    def _on_command(self, msg):
        now = time.monotonic()
        self.arm_q(now)                          # up to now with the command before
        self.commands.append((now, np.array(msg.data)))

    def arm_q(self, now=None):
        """Return the arm's angles now: THETA0 moved on by every command received [rad]."""
        now = time.monotonic() if now is None else now
        if self.commands and self._q_at is not None:
            self._q = self._q + self.commands[-1][1] * (now - self._q_at)
        self._q_at = now
        return self._q.copy()

    def publish(self, q=None, names=None, positions=None, shuffle=True, stamp=None):
        """Publish one joint state: ``q`` (default: the arm's) on the arm (0.3 elsewhere)."""
        q = self.arm_q() if q is None else q
        names = list(BAXTER_JOINTS) if names is None else names
        if positions is None:
            full = dict.fromkeys(BAXTER_JOINTS, 0.3)
            full.update(zip(ARM, q))
            if shuffle:
                names = random.sample(names, len(names))
            positions = [full[n] for n in names]
        msg = JointState(name=names, position=[float(p) for p in positions])
        msg.header.stamp = stamp or self.node.get_clock().now().to_msg()
        self.state_pub.publish(msg)

    def spin(self, seconds, publish=None, rate_hz=100.0):
        """
        Spin for ``seconds``, calling ``publish()`` at ``rate_hz`` if given.

        Only for a stimulus or an observation window of a set length ("no joint states
        for 0.4 s", "the command stays zero for 0.3 s"); to wait for something, use
        `spin_until`.
        """
        end = time.monotonic() + seconds
        step = spinner(self.executor, publish, rate_hz)
        while time.monotonic() < end:
            step()

    def spin_until(self, predicate, timeout=10.0, what='the condition', publish=None,
                   rate_hz=100.0):
        """Spin until ``predicate()`` is true (`spin_until`); return the monotonic time."""
        return spin_until(self.executor, predicate, timeout, what, publish, rate_hz)

    def moving_since(self, start):
        """Whether a command with a non-zero velocity arrived at or after ``start``."""
        return any(t >= start and np.abs(c).max() > 0 for t, c in self.commands)

    def commands_between(self, start, end):
        """Commands received in [start, end] (monotonic seconds)."""
        return [c for t, c in self.commands if start <= t <= end]

    def faults(self, since=0):
        return {v.value for s in self.diagnostics[since:] for v in s.values
                if v.key == 'faults'} - {''}

    def last_faults(self):
        """Return the fault names of the controller's last diagnostic (a set)."""
        for status in reversed(self.diagnostics):
            for v in status.values:
                if v.key == 'faults':
                    return set(filter(None, v.value.split(',')))
        return set()

    def modes(self, since=0):
        return [v.value for s in self.diagnostics[since:] for v in s.values if v.key == 'mode']
