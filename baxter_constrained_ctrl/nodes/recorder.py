"""
A bag recorder node: every topic of `interface.TOPIC_TYPES`, serialised bytes as received.

It subscribes with ``raw=True``, so messages go to the bag exactly as they crossed DDS
(CDR), stamped with the receive time, as ``ros2 bag record`` does.
"""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile

from .messages import message_class
from ..bagtools.bagio import BagWriter, LATCHED_TOPICS
from ..interface import (DIAGNOSTICS_TOPIC, JOINT_STATE_TOPIC, TOPIC_TYPES,
                         VELOCITY_COMMAND_TOPIC)


class BagRecorder(Node):
    """Record ``topics`` (`bagio.topics_for` the run) into ``writer`` until destroyed."""

    def __init__(self, writer: BagWriter, topics: dict[str, str] = TOPIC_TYPES,
                 joint_state_topic: str = JOINT_STATE_TOPIC,
                 command_topic: str = VELOCITY_COMMAND_TOPIC,
                 **kwargs) -> None:
        super().__init__('baxter_ctrl_recorder', **kwargs)
        self.writer = writer
        self.joint_state_topic = joint_state_topic
        self.command_topic = command_topic
        self.finished = False             # the controller reported mode 'done'
        self.mode = ''                    # the controller's mode in its last diagnostic
        self.faults: set[str] = set()        # the faults of the last diagnostic
        self.stops: list[set[str]] = []      # each halt of a run (to idle): its faults
        self.robot_ready = False          # the controller's last diagnostic: no robot_disabled
        self.heard: set[str] = set()
        self.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self._on_diagnostics, 10)
        for topic, type_name in topics.items():
            durability = (DurabilityPolicy.TRANSIENT_LOCAL if topic in LATCHED_TOPICS
                          else DurabilityPolicy.VOLATILE)    # /robot_description: latched
            self.create_subscription(message_class(type_name), topic, self._make_callback(topic),
                                     QoSProfile(depth=1000, durability=durability), raw=True)

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            values = {v.key: v.value for v in status.values}
            if 'mode' not in values:
                continue
            self.finished |= values['mode'] == 'done'
            names = set(filter(None, values.get('faults', '').split(',')))
            if self.mode in ('tracking', 'paused') and values['mode'] == 'idle':
                self.stops.append(names)
            self.mode, self.faults = values['mode'], names
            self.robot_ready = 'robot_disabled' not in names

    def hears_everything(self) -> bool:
        """
        Return True once joint states, commands and diagnostics came, the robot ready.

        And once the controller has its joint states too: its last diagnostic has no
        ``stale_input`` (the recorder may hear the mock before the controller does).
        """
        return {self.joint_state_topic, self.command_topic, DIAGNOSTICS_TOPIC} <= self.heard and \
            self.robot_ready and 'stale_input' not in self.faults

    def waiting_for(self) -> str:
        """Return what `hears_everything` still waits for, in words."""
        missing = sorted({self.joint_state_topic, self.command_topic, DIAGNOSTICS_TOPIC}
                         - self.heard)
        why = [f'nothing heard on {", ".join(missing)}'] if missing else []
        if self.faults:
            why.append(f"the controller's faults: {', '.join(sorted(self.faults))}")
        return '; '.join(why) or 'nothing'

    def _make_callback(self, topic: str):
        def record(data: bytes) -> None:
            self.writer.write(topic, self.get_clock().now().nanoseconds, data)
            self.heard.add(topic)
        return record
