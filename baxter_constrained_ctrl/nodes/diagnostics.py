"""
The controller's ``/diagnostics``: its mode and faults, on every change and at 10 Hz.

One ``DiagnosticStatus`` named ``<node>: constrained controller``: level OK, WARN (a
degraded command: a fallback, a scaling) or ERROR (the arm halted for a reason outside the
controller: stale or invalid input, robot disabled, another commander), the faults with
their reasons in the message, and key/values for tools to read.
"""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from .ros_common import now_s
from ..interface import DIAGNOSTICS_TOPIC, HARDWARE_ID
from ..runtime.control_loop import Fault, LoopOutput

DIAGNOSTIC_PERIOD_S = 0.1
"""An unchanged status is published again this often [s]."""


class Diagnostics:
    """Publishes the loop's status when it changes, and every `DIAGNOSTIC_PERIOD_S`."""

    def __init__(self, node: Node) -> None:
        self.node = node
        self.publisher = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        self._last: tuple[tuple | None, float] = (None, -1.0)

    def publish(self, output: LoopOutput, controller: str, fallbacks: int,
                skipped_periods: int, node_fault: Fault | None = None,
                task: dict[str, str] | None = None) -> None:
        """
        Publish the status of the period that produced ``output`` if it is due.

        ``node_fault`` is the node's own (``overloaded``), beside the loop's; ``task`` the
        task interface's key/values (`TaskServer.status`), a change of which is published
        at once.
        """
        if node_fault is not None:
            output = output._replace(faults=output.faults + (node_fault,))
        names = tuple(f.name for f in output.faults)
        task = task or {}
        key = (output.mode, names, tuple(task.values()))
        now = now_s(self.node)
        if key == self._last[0] and now - self._last[1] < DIAGNOSTIC_PERIOD_S:
            return
        self._last = (key, now)
        level = DiagnosticStatus.OK
        if output.faults:
            level = (DiagnosticStatus.ERROR if any(f.name.is_error for f in output.faults)
                     else DiagnosticStatus.WARN)
        status = DiagnosticStatus(
            level=level, name=f'{self.node.get_name()}: constrained controller',
            hardware_id=HARDWARE_ID,
            message=output.mode + ''.join(f'; {f.name}: {f.message}' for f in output.faults))
        status.values = [KeyValue(key='mode', value=output.mode),
                         KeyValue(key='controller', value=controller),
                         KeyValue(key='faults', value=','.join(names)),
                         KeyValue(key='fallbacks', value=str(fallbacks)),
                         KeyValue(key='skipped_periods', value=str(skipped_periods)),
                         KeyValue(key='input_age_s', value=f'{output.input_age_s:.4f}'),
                         *(KeyValue(key=k, value=v) for k, v in task.items())]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.node.get_clock().now().to_msg()
        self.publisher.publish(msg)


__all__ = ['DIAGNOSTIC_PERIOD_S', 'Diagnostics']
