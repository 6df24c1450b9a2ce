"""
The parameter schema's building blocks: `ParameterSpec`, `validate`, the YAML rules.

A parameter is a `ParameterSpec`: name, default, description and, where one exists, a
range or a set of choices. The ROS nodes declare exactly these (with descriptors and
ranges); the offline tools check the same YAML files against them.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import re
from typing import Any, Mapping

import yaml

from ..errors import InvalidParameter

WILDCARD = '/**'
ROS_PARAMETERS = ('use_sim_time', 'start_type_description_service')
"""Parameters every rclpy node declares itself: accepted in a file, unused offline."""


class YamlLoader(yaml.SafeLoader):
    """SafeLoader that reads ``1e-3`` as a float, as ROS 2's parameter parser does."""


YamlLoader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)$'),
    list('-+0123456789'))


@dataclass(frozen=True)
class ParameterSpec:
    """A parameter: its default, meaning and allowed values (closed range [lo, hi])."""

    name: str
    default: Any
    description: str
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] | None = None
    length: int | None = None          # fixed length of a list parameter
    positive: bool = False             # strictly > 0 (on top of [lo, hi])
    dynamic: bool = False              # may change while the node runs


def validate(name: str, value: Any, specs: Mapping[str, ParameterSpec]) -> Any:
    """
    Return ``value`` checked against the spec of ``name``; raise `InvalidParameter`.

    ``specs`` is the node's schema (`controller.SPECS`, `mock.MOCK_SPECS`) by name.
    """
    spec = specs.get(name)
    if spec is None:
        raise InvalidParameter(
            f'unknown parameter {name!r}; known parameters: {", ".join(sorted(specs))}')
    default = spec.default
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise InvalidParameter(f'{name} must be true or false, got {value!r}')
        return value
    if isinstance(default, str):
        if not isinstance(value, str):
            raise InvalidParameter(f'{name} must be a string, got {value!r}')
        if spec.choices and value not in spec.choices:
            raise InvalidParameter(
                f'{name} must be one of {", ".join(spec.choices)}, got {value!r}')
        return value
    if isinstance(default, list):
        if not isinstance(value, (list, tuple)):
            raise InvalidParameter(f'{name} must be a list, got {value!r}')
        if spec.length is not None and len(value) != spec.length:
            raise InvalidParameter(
                f'{name} must have {spec.length} entries, got {len(value)}')
        if all(isinstance(x, str) for x in default):
            if not all(isinstance(x, str) for x in value):
                raise InvalidParameter(f'{name} must be a list of strings, got {value!r}')
            return list(value)
        return [_number(name, x, spec, float) for x in value]
    kind = int if isinstance(default, int) else float
    return _number(name, value, spec, kind)


def _number(name: str, value: Any, spec: ParameterSpec, kind: type) -> float | int:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidParameter(f'{name} must be a number, got {value!r}')
    if kind is int and int(value) != value:
        raise InvalidParameter(f'{name} must be an integer, got {value!r}')
    value = kind(value)
    if not math.isfinite(value):
        raise InvalidParameter(f'{name} must be finite, got {value!r}')
    if spec.lo is not None and spec.hi is not None and not spec.lo <= value <= spec.hi:
        raise InvalidParameter(f'{name} must be in [{spec.lo:g}, {spec.hi:g}], got {value!r}')
    if spec.positive and value <= 0:
        raise InvalidParameter(f'{name} must be > 0, got {value!r}')
    return value


__all__ = ['ParameterSpec', 'ROS_PARAMETERS', 'validate', 'WILDCARD', 'YamlLoader']
