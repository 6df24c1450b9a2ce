"""ROS message classes by the names `interface` gives them (``std_msgs/msg/String``)."""

from __future__ import annotations

from functools import cache
import importlib

from ..interface import COMMAND_MESSAGES


@cache
def message_class(type_name: str) -> type:
    """Return the class of ``package/msg/Name`` (imported on first use)."""
    package, kind, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def command_message(command_type: str) -> type:
    """Return the message class a ``command_type`` publishes (`interface.COMMAND_MESSAGES`)."""
    return message_class(COMMAND_MESSAGES[command_type])


__all__ = ['command_message', 'message_class']
