"""
The parameter reference, ``doc/parameters.md``, written from the schema of both nodes.

Regenerate it after changing a `ParameterSpec` (``test/test_parameter_reference.py`` fails
while the file is out of date)::

    python -m baxter_constrained_ctrl.params.reference > doc/parameters.md
"""

from __future__ import annotations

import math
import sys
from typing import Any, Iterable

from .controller import CONTROLLER_PARAMETERS
from .mock import MOCK_PARAMETERS
from .schema import ParameterSpec

COMMAND = 'python -m baxter_constrained_ctrl.params.reference > doc/parameters.md'
"""The command that regenerates ``doc/parameters.md``."""

NODES: tuple[tuple[str, str, tuple[ParameterSpec, ...]], ...] = (
    ('controller_node', 'the controller (`baxter_constrained_ctrl.params.controller`)',
     CONTROLLER_PARAMETERS),
    ('mock_baxter', 'the mock Baxter (`baxter_constrained_ctrl.params.mock`)',
     MOCK_PARAMETERS),
)


def ros_type(default: Any) -> str:
    """Return the ROS 2 parameter type a node declares for ``default``."""
    if isinstance(default, bool):
        return 'bool'
    if isinstance(default, int):
        return 'integer'
    if isinstance(default, float):
        return 'double'
    if isinstance(default, str):
        return 'string'
    if isinstance(default, (list, tuple)):
        if default and all(isinstance(x, str) for x in default):
            return 'string_array'
        if default and all(isinstance(x, int) and not isinstance(x, bool) for x in default):
            return 'integer_array'
        return 'double_array'
    raise TypeError(f'no ROS parameter type for a default of type {type(default).__name__}')


def _number(x: float) -> str:
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float) and math.isfinite(x) and x == int(x) and abs(x) < 1e6:
        return f'{x:.1f}'
    return f'{x:g}'


def _default(default: Any) -> str:
    if isinstance(default, bool):
        return 'true' if default else 'false'
    if isinstance(default, str):
        return f"`'{default}'`"
    if isinstance(default, (list, tuple)):
        items = ', '.join(repr(x) if isinstance(x, str) else _number(x) for x in default)
        return f'`[{items}]`'
    return f'`{_number(default)}`'


def allowed(spec: ParameterSpec) -> str:
    """Return the range or choices of ``spec`` as the reference writes them."""
    parts = []
    if spec.choices:
        parts.append(' \\| '.join(f'`{c}`' for c in spec.choices))
    if spec.lo is not None or spec.hi is not None:
        lo = '' if spec.lo is None else _number(spec.lo)
        hi = '' if spec.hi is None else _number(spec.hi)
        bracket = '(' if spec.positive and spec.lo == 0 else '['
        parts.append(f'{bracket}{lo}, {hi}]' + (' each' if spec.length else ''))
    elif spec.positive:
        parts.append('> 0')
    if spec.length:
        parts.append(f'{spec.length} entries')
    return ', '.join(parts)


def _cell(text: str) -> str:
    return text.replace('|', '\\|').replace('\n', ' ')


def table(specs: Iterable[ParameterSpec]) -> list[str]:
    """Return the Markdown table of ``specs``, one row a parameter, in schema order."""
    lines = ['| name | type | default | range or choices | dynamic | description |',
             '|---|---|---|---|---|---|']
    for spec in specs:
        lines.append(f'| `{spec.name}` | {ros_type(spec.default)} | {_default(spec.default)} '
                     f'| {allowed(spec)} | {"yes" if spec.dynamic else "no"} '
                     f'| {_cell(spec.description)} |')
    return lines


def reference() -> str:
    """Return the text of ``doc/parameters.md``."""
    lines = [
        '# Parameters',
        '',
        f'<!-- Generated from the schema: {COMMAND} -->',
        '',
        'Every parameter of both nodes, as they declare it (a `ParameterDescriptor` with its',
        'description and, where there is one, its range). The offline tools check the same',
        'parameter files against the same schema. *dynamic*: may be set while the node runs',
        '(`ros2 param set`), taking effect at the next period; any other parameter is read at',
        'start-up and a set is refused with the reason. A value out of range is refused and',
        'the old one kept; at start-up it stops the node with one line. A range written',
        '`(0, hi]` excludes 0.',
        '',
        'Parameter files are keyed by node name (`controller_node: ros__parameters:`,',
        '`mock_baxter: ros__parameters:`); see `config/`.',
    ]
    for node, what, specs in NODES:
        lines += ['', f'## {node}', '', f'{len(specs)} parameters of {what}.', '']
        lines += table(specs)
    return '\n'.join(lines) + '\n'


def main() -> int:
    """Write the reference to standard output."""
    sys.stdout.write(reference())
    return 0


__all__ = ['allowed', 'COMMAND', 'main', 'reference', 'ros_type', 'table']

if __name__ == '__main__':
    sys.exit(main())
