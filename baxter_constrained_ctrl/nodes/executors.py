"""
Serving a node: the executor of its ``executor`` parameter, on a real-time thread if asked.

``events`` is rclpy's C++ EventsExecutor (needed for 500 Hz here), ``single_threaded``
the stable Python one. `configure_realtime` applies the ``thread_priority``,
``lock_memory`` and ``cpu_affinity`` parameters to the serving thread before the executor
exists, so that the executor's own timer thread inherits them.
"""

from __future__ import annotations

from contextlib import contextmanager
from typing import Any, Iterator, Mapping

from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

from .lifecycle import running
from ..runtime.realtime import apply_realtime, refusal_warning


@contextmanager
def serving(node: Node, name: str) -> Iterator[Executor]:
    """Give an executor of kind ``name`` (one of `params.EXECUTORS`) serving ``node``."""
    if name == 'events':
        executor = EventsExecutor(context=node.context)
    else:
        executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        yield executor
    finally:
        executor.remove_node(node)
        executor.shutdown()


def configure_realtime(node: Node, values: Mapping[str, Any]) -> list[str]:
    """
    Apply ``thread_priority``, ``lock_memory``, ``cpu_affinity``, ``poll_idle`` of ``values``.

    Logs what took effect, or one warning naming what was refused and how to grant it;
    never raises (the node runs on without). Returns what was refused.
    """
    priority, lock = int(values['thread_priority']), bool(values['lock_memory'])
    cpus, poll = str(values['cpu_affinity']), bool(values.get('poll_idle', False))
    refused = apply_realtime(priority, lock, cpus, poll_idle=poll)
    if refused:
        node.get_logger().warning(refusal_warning(refused))
    elif priority or lock or cpus:
        node.get_logger().info(
            f"real-time: {f'SCHED_FIFO priority {priority}' if priority else 'normal scheduler'}"
            f"{', memory locked' if lock else ''}{f', CPUs {cpus}' if cpus else ''}"
            f"{', idle CPUs polling' if poll else ''}")
    return refused


def spin_until_stopped(node: Node, executor_name: str,
                       realtime: Mapping[str, Any] | None = None) -> None:
    """
    Serve ``node``'s callbacks until `STOP_REQUESTED` is set or the context ends.

    With ``realtime`` (a mapping holding the three real-time parameters) the serving
    thread is configured by `configure_realtime` first (before the executor, whose timer
    thread inherits it: the mock's timers drive its publishing).
    """
    if realtime is not None:
        configure_realtime(node, realtime)
    with serving(node, executor_name) as executor:
        while running(node):
            executor.spin_once(timeout_sec=0.05)


__all__ = ['configure_realtime', 'serving', 'spin_until_stopped']
