"""
The nodes' parameters on the ROS side: declared from the schema, with ranges, and --help.

Every `ParameterSpec` becomes a declared parameter with a `ParameterDescriptor` (its
description, and an integer or floating-point range where one exists), so rclpy refuses
an out-of-range value with ``successful=False``; the schema's own rules (choices,
lengths, > 0) are checked on top.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any, Iterable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.utilities import remove_ros_args

from ..params import ParameterSpec, validate


def descriptor(spec: ParameterSpec) -> ParameterDescriptor:
    """Build the ROS descriptor of a spec: its description and, where one exists, a range."""
    text = spec.description
    if spec.choices:
        text += f' (one of: {", ".join(spec.choices)})'
    if not spec.dynamic:
        text += ' [read at start-up]'
    d = ParameterDescriptor(description=text, read_only=False)
    if spec.lo is not None and spec.hi is not None and not isinstance(spec.default, list):
        if isinstance(spec.default, bool):
            pass
        elif isinstance(spec.default, int):
            d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi),
                                            step=0)]
        elif isinstance(spec.default, float):
            d.floating_point_range = [FloatingPointRange(from_value=float(spec.lo),
                                                         to_value=float(spec.hi), step=0.0)]
    return d


def declare_all(node: Node, specs: Iterable[ParameterSpec]) -> dict[str, Any]:
    """
    Declare every spec on ``node`` and return the values it starts with.

    An override (``-p name:=value`` or a parameter file's entry) of a parameter the node
    does not declare is refused with the list of the declared ones, instead of being
    silently ignored (``-p alpah:=0.9`` would otherwise run with the default alpha).
    """
    specs = tuple(specs)
    known = {spec.name for spec in specs} | set(node._parameters)   # use_sim_time, ...
    unknown = sorted(set(node._parameter_overrides) - known)
    if unknown:
        raise ParameterException(
            f'unknown parameter(s) {", ".join(unknown)} for {node.get_name()}; declared: '
            f'{", ".join(sorted(known))}', unknown)
    values = {}
    schema = {spec.name: spec for spec in specs}
    for spec in specs:
        parameter = node.declare_parameter(spec.name, spec.default, descriptor(spec))
        value = parameter.value
        value = list(value) if isinstance(value, (list, tuple)) or (
            hasattr(value, 'tolist')) else value
        # the schema's own rules (choices, lengths, > 0): ROS checks ranges only
        values[spec.name] = validate(spec.name, value, schema)
    return values


def print_help(prog: str, summary: str, specs: Iterable[ParameterSpec]) -> None:
    """Print what ``--help`` shows for a node: usage and every parameter with its default."""
    print(f'usage: {prog} [--ros-args --params-file FILE -p name:=value ...]\n\n{summary}\n')
    print('parameters:')
    for spec in specs:
        print(f'  {spec.name} (default {spec.default!r}): {spec.description}')


def wants_help(argv: list[str] | None) -> bool:
    """Return True if the non-ROS arguments ask for --help (-h)."""
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument('-h', '--help', action='store_true')
    args, _ = parser.parse_known_args(remove_ros_args(argv if argv is not None else sys.argv)[1:])
    return bool(args.help)


__all__ = ['declare_all', 'descriptor', 'print_help', 'wants_help']
