"""
Baxter's own interface, for ``command_type: baxter_joint_command``: enable state, timeout, rate.

The robot reports whether it may move on ``robot_state_topic`` (AssemblyState, through
`RobotStateMonitor`); the controller publishes the command timeout it wants (the robot
holds its angles once no command came for that long) and, above 100 Hz, the joint-state
rate it needs, both latched and again every `ANNOUNCE_PERIOD_S`; on exit the rate goes
back to Baxter's 100 Hz.
"""

from __future__ import annotations

import time
from typing import Callable

from baxter_core_msgs.msg import AssemblyState
from rclpy.duration import Duration
from rclpy.node import Node
from std_msgs.msg import Float64, UInt16

from .command_port import FINAL_ACK_TIMEOUT_S
from .ros_common import LATCHED
from ..params import ControllerConfig
from ..runtime.baxter_robot import (AssemblyStatus, DEFAULT_JOINT_STATE_RATE_HZ,
                                    joint_state_rate_for, RobotStateMonitor)

ANNOUNCE_PERIOD_S = 1.0
"""The timeout and the joint-state rate are published again this often [s]."""


class BaxterInterface:
    """Robot state in, command timeout and joint-state rate out."""

    def __init__(self, node: Node, config: ControllerConfig) -> None:
        self.monitor = RobotStateMonitor(config.robot_state_timeout)
        node.create_subscription(AssemblyState, config.robot_state_topic, self._on_robot_state,
                                 10)
        self.timeout_pub = node.create_publisher(Float64, config.command_timeout_topic, LATCHED)
        self.rate_pub = node.create_publisher(UInt16, config.joint_state_rate_topic, LATCHED)
        self._timeout_msg = Float64(data=config.baxter_command_timeout)
        rate_hz = joint_state_rate_for(config.rate_hz)
        self._rate_msg = None if rate_hz is None else UInt16(data=rate_hz)
        self.announce()

    @property
    def housekeeping(self) -> tuple[float, Callable[[], None]]:
        """Return ``(period [s], callback)`` of what it publishes every so often."""
        return ANNOUNCE_PERIOD_S, self.announce

    def _on_robot_state(self, msg: AssemblyState) -> None:
        self.monitor.on_state(AssemblyStatus(msg.enabled, msg.stopped, msg.error,
                                             msg.estop_button, msg.estop_source),
                              time.monotonic())

    def ready(self, now_s: float) -> tuple[bool, str]:
        """Return whether the robot may be commanded at ``now_s`` (monotonic [s]), and why not."""
        return self.monitor.check(now_s)

    def announce(self) -> None:
        """Publish the command timeout, and the raised joint-state rate if there is one."""
        self.timeout_pub.publish(self._timeout_msg)
        if self._rate_msg is not None:
            self.rate_pub.publish(self._rate_msg)

    def restore(self) -> None:
        """On exit: Baxter's 100 Hz joint states back, delivered (if the rate was raised)."""
        if self._rate_msg is not None:
            self.rate_pub.publish(UInt16(data=DEFAULT_JOINT_STATE_RATE_HZ))
            self.rate_pub.wait_for_all_acked(Duration(seconds=FINAL_ACK_TIMEOUT_S))


__all__ = ['ANNOUNCE_PERIOD_S', 'BaxterInterface']
