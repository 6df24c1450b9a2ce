"""
The nodes' parameters on the ROS side: declared from the schema, with ranges, and --help.

Every `ParameterSpec` becomes a declared parameter with a `ParameterDescriptor` (its
description, an integer or floating-point range where one exists, ``read_only`` unless
the spec is dynamic), so rclpy refuses an out-of-range value with ``successful=False``;
the schema's own rules (choices, lengths, > 0) are checked on top. `StartupParameters`
refuses a run-time change of any other parameter with the reason, and
`check_parameter_files` reads the node's ``--params-file`` files as the offline tools do.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any, Iterable

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.utilities import remove_ros_args

from ..errors import InvalidParameter
from ..params import ParameterSpec, read_parameter_file, validate

ROS_FLAGS_WITH_A_VALUE = frozenset({'-r', '--remap', '-p', '--param', '--params-file', '-e',
                                    '--enclave', '--log-level', '--log-config-file',
                                    '--log-file-name'})
"""The ``--ros-args`` flags that take the next argument as their value (rcl's)."""


def descriptor(spec: ParameterSpec) -> ParameterDescriptor:
    """Build the ROS descriptor of a spec: its description and, where one exists, a range."""
    text = spec.description
    if spec.choices:
        text += f' (one of: {", ".join(spec.choices)})'
    if not spec.dynamic:
        text += ' [read at start-up]'
    d = ParameterDescriptor(description=text, read_only=not spec.dynamic)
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
        # rclpy types an empty list as a byte array: declare such a list a double array
        # without a default (unset reads as the empty default)
        empty = spec.default == []
        parameter = node.declare_parameter(
            spec.name, Parameter.Type.DOUBLE_ARRAY if empty else spec.default,
            descriptor(spec))
        value = spec.default if empty and parameter.value is None else parameter.value
        value = list(value) if isinstance(value, (list, tuple)) or (
            hasattr(value, 'tolist')) else value
        # the schema's own rules (choices, lengths, > 0): ROS checks ranges only
        values[spec.name] = validate(spec.name, value, schema)
    return values


class StartupParameters:
    """
    Mix into a `Node` before it: only the dynamic parameters change while it runs.

    A change of any other declared parameter (``use_sim_time`` included) is refused with
    the reason, through ``set_parameters`` and the node's ``~/set_parameters`` service
    alike; rclpy's own read-only check would refuse it without one. Set
    ``parameter_specs`` to the node's schema.
    """

    parameter_specs: tuple[ParameterSpec, ...] = ()

    def set_parameters(self, parameter_list):
        """Set each parameter on its own (`set_parameters_atomically`), as rclpy does."""
        return [self.set_parameters_atomically([parameter]) for parameter in parameter_list]

    def set_parameters_atomically(self, parameter_list):
        """Refuse the set if it changes a start-up parameter; else set it as rclpy does."""
        dynamic = {spec.name for spec in self.parameter_specs if spec.dynamic}
        for parameter in parameter_list:
            if parameter.name not in dynamic and self.has_parameter(parameter.name):
                return SetParametersResult(successful=False, reason=(
                    f'{parameter.name} is read at start-up; restart the node to change it'))
        return super().set_parameters_atomically(parameter_list)


def parameter_files(argv: list[str]) -> list[str]:
    """Return the files of every ``--params-file FILE`` in the ``--ros-args`` of ``argv``."""
    files, in_ros_args, i = [], False, 0
    while i < len(argv):
        arg = argv[i]
        if arg == '--ros-args':
            in_ros_args = True
        elif arg == '--' and in_ros_args:
            in_ros_args = False
        elif in_ros_args and arg in ROS_FLAGS_WITH_A_VALUE:
            if arg == '--params-file' and i + 1 < len(argv):
                files.append(argv[i + 1])
            i += 1
        i += 1
    return files


def check_parameter_files(argv: list[str]) -> None:
    """
    Read every ``--params-file`` of ``argv`` as the offline tools do; `InvalidParameter`.

    A misspelled node name or parameter, a value of the wrong ROS type, YAML the
    package's rules refuse (a key given twice, a merge key): the node refuses to start
    with the tools' own message, where ROS 2 would silently ignore a section it does not
    recognise, or take one of the two values.
    """
    for path in parameter_files(argv):
        read_parameter_file(path)


def parameter_file_problem(argv: list[str]) -> str:
    """Return why the tools refuse a ``--params-file`` of ``argv`` ('' if they refuse none)."""
    try:
        check_parameter_files(argv)
    except InvalidParameter as exc:
        return str(exc)
    return ''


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


__all__ = ['check_parameter_files', 'declare_all', 'descriptor', 'parameter_file_problem',
           'parameter_files', 'print_help', 'StartupParameters', 'wants_help']
