"""Small ROS conversions the nodes share: the latched QoS, the node clock, message stamps."""

from __future__ import annotations

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile

LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""Baxter's latched topics (command timeout, joint-state rate): late joiners get the last."""


def now_s(node: Node) -> float:
    """Return the node clock's time [s]."""
    return node.get_clock().now().nanoseconds * 1e-9


def stamp_ns(stamp) -> int:
    """Convert a builtin_interfaces/Time to integer nanoseconds."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


__all__ = ['LATCHED', 'now_s', 'stamp_ns']
