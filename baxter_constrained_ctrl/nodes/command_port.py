"""
The controller's command output: joint velocities in the message its ``command_type`` takes.

``float64_array`` (std_msgs/Float64MultiArray, in the joints' order), ``joint_state``
(sensor_msgs/JointState, names and velocities, stamped) or ``baxter_joint_command``
(baxter_core_msgs/JointCommand in VELOCITY_MODE). The message is built once and refilled
where its type allows: a constructor and its per-element type checks cost more than the
publication itself; ``array('d')`` fields are taken as they are.
"""

from __future__ import annotations

from array import array
from typing import Sequence

import numpy as np
from rclpy.duration import Duration
from rclpy.node import Node

from .messages import command_message
from ..interface import command_topic_for, VELOCITY_MODE

FINAL_ACK_TIMEOUT_S = 0.5
"""How long the last (zero) command waits for its subscribers' acknowledgement [s]."""


class CommandPort:
    """Publishes the joint velocities of ``joints`` on the topic of ``command_type``."""

    def __init__(self, node: Node, command_type: str, command_topic: str,
                 joints: Sequence[str]) -> None:
        self.node = node
        self.command_type = command_type
        self.joints = list(joints)
        self.publisher = node.create_publisher(command_message(command_type),
                                               command_topic_for(command_type, command_topic),
                                               10)
        self._baxter = None
        if command_type == 'baxter_joint_command':
            self._baxter = command_message(command_type)(mode=VELOCITY_MODE, names=self.joints)

    @property
    def topic_name(self) -> str:
        """Return the resolved topic commands go to."""
        return self.publisher.topic_name

    def publish(self, theta_dot: np.ndarray) -> None:
        """Publish joint velocities [rad/s] in the ``joints`` order."""
        velocities = array('d', np.asarray(theta_dot, dtype=float).tobytes())
        if self._baxter is not None:                   # built once, refilled
            self._baxter.command = velocities
            self.publisher.publish(self._baxter)
            return
        kind = command_message(self.command_type)
        if self.command_type == 'joint_state':
            msg = kind(name=self.joints, velocity=velocities)
            msg.header.stamp = self.node.get_clock().now().to_msg()
        else:
            msg = kind(data=velocities)
        self.publisher.publish(msg)

    def publish_zero(self, wait_for_ack: bool = False) -> None:
        """Publish a zero command; with ``wait_for_ack``, until every subscriber has it."""
        self.publish(np.zeros(len(self.joints)))
        if wait_for_ack:
            self.publisher.wait_for_all_acked(Duration(seconds=FINAL_ACK_TIMEOUT_S))


__all__ = ['CommandPort', 'FINAL_ACK_TIMEOUT_S']
