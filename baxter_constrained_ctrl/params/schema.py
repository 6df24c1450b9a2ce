"""
The parameter schema's building blocks: `ParameterSpec`, `validate`, the file rules.

A parameter is a `ParameterSpec`: name, default, description and, where one exists, a
range or a set of choices. The ROS nodes declare exactly these (with descriptors and
ranges); the offline tools check the same YAML files against them.

Every text file the package reads (parameter files, waypoints, a bag's parameters and
metadata) is read by `read_text` (UTF-8, bounded) and every YAML text by `load_yaml`
(`YamlLoader`'s rules): one set of rules for the nodes and the tools.
"""

from __future__ import annotations

import codecs
from dataclasses import dataclass
import math
from pathlib import Path
import re
from typing import Any, Mapping

import yaml

from ..errors import InvalidParameter, shown

WILDCARD = '/**'
ROS_PARAMETERS = ('use_sim_time', 'start_type_description_service')
"""Parameters every rclpy node declares itself: accepted in a file, unused offline."""
MAX_YAML_BYTES = 1 << 20
"""A parameter file (or any YAML the package reads) is at most 1 MiB."""
MAX_MESSAGE_CHARACTERS = 400
"""A YAML parser's own message is cut to this many characters."""
_MERGE_TAG = 'tag:yaml.org,2002:merge'


class YamlRefused(yaml.MarkedYAMLError):
    """YAML that parses but that the package does not accept (`YamlLoader`)."""


class YamlLoader(yaml.SafeLoader):
    """
    The package's YAML rules: plain data, as ROS 2's parameter parser types it.

    A SafeLoader (no Python objects) that reads ``1e-3`` as a float, as ROS 2 does, and
    refuses what lets a small file stand for a huge or an ambiguous one: aliases
    (``*name``: a few hundred bytes of them expand to gigabytes), merge keys (``<<``),
    more than one document (``---``) and a key given twice in a mapping.
    """

    def compose_node(self, parent, index):
        """Refuse an alias (``*name``) where a node is expected."""
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise YamlRefused(None, None, f'an alias (*{event.anchor[:40]}) is not '
                              'accepted: write the value out', event.start_mark)
        return super().compose_node(parent, index)

    def get_single_node(self):
        """Return the one document's root node; refuse a second document."""
        self.get_event()                                   # the stream's start
        document = None
        if not self.check_event(yaml.StreamEndEvent):
            document = self.compose_document()
        if not self.check_event(yaml.StreamEndEvent):
            raise YamlRefused(None, None, 'a second document (---) is not accepted: a file '
                              'holds one', self.get_event().start_mark)
        self.get_event()
        return document

    def construct_mapping(self, node, deep=False):
        """Build a mapping; refuse a merge key (``<<``) and a key given twice."""
        if isinstance(node, yaml.MappingNode):
            seen: dict[Any, Any] = {}
            for key_node, _ in node.value:
                if key_node.tag == _MERGE_TAG:
                    raise YamlRefused(None, None, 'a merge key (<<) is not accepted: write '
                                      'the entries out', key_node.start_mark)
                if isinstance(key_node, yaml.ScalarNode):
                    key = self.construct_object(key_node)
                    if key in seen:
                        raise YamlRefused(
                            None, None, f'the key {shown(key, 40)} is given twice (first on '
                            f'line {seen[key].line + 1})', key_node.start_mark)
                    seen[key] = key_node.start_mark
        return super().construct_mapping(node, deep)


YamlLoader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)$'),
    list('-+0123456789'))


def load_yaml(text: str, source: str) -> Any:
    """
    Return the data of a YAML text by `YamlLoader`'s rules; `InvalidParameter` if refused.

    ``source`` names the text in the message (a file, ``--set alpha=...``); the parser's
    own message is cut to `MAX_MESSAGE_CHARACTERS`.
    """
    try:
        return yaml.load(text, Loader=YamlLoader)
    except yaml.YAMLError as exc:
        if isinstance(exc, YamlRefused):
            mark = exc.problem_mark
            raise InvalidParameter(f'{source}: line {mark.line + 1}, column {mark.column + 1}: '
                                   f'{exc.problem}') from None
        raise InvalidParameter(f'{source} is not valid YAML: '
                               f'{_clip(" ".join(str(exc).split()))}') from None
    except ValueError as exc:          # e.g. an integer of more digits than Python converts
        raise InvalidParameter(f'{source}: a value YAML cannot convert: '
                               f'{_clip(str(exc))}') from None


def read_text(path: str | Path, what: str, max_bytes: int = MAX_YAML_BYTES,
              expected: str = '') -> str:
    """
    Return the text of the UTF-8 file ``path`` (a leading byte-order mark dropped).

    Refused with `InvalidParameter` naming ``what`` (e.g. 'parameter file') and the
    file: a file that cannot be read, one larger than ``max_bytes``, one that is not
    UTF-8 (with the line, column and byte where it is not, and ``expected``, what the
    file should be, if given).
    """
    path = Path(path)
    try:
        with open(path, 'rb') as stream:
            data = stream.read(max_bytes + 1)
    except OSError as exc:
        raise InvalidParameter(f'cannot read {what} {path}: {exc.strerror}') from None
    if len(data) > max_bytes:
        raise InvalidParameter(f'{what} {path} is larger than {_size(max_bytes)}; a {what} '
                               f'is at most {_size(max_bytes)}')
    try:
        text = data.decode('utf-8')
    except UnicodeDecodeError as exc:
        line = data.count(b'\n', 0, exc.start) + 1
        column = exc.start - (data.rfind(b'\n', 0, exc.start) + 1) + 1
        where = f'byte 0x{data[exc.start]:02x} at line {line}, column {column} (byte {exc.start})'
        if expected:
            raise InvalidParameter(f'{what} {path} is not {expected}: {where} is not UTF-8') \
                from None
        raise InvalidParameter(f'{what} {path} is not UTF-8: {where}; save it as UTF-8') from None
    return text.removeprefix(codecs.BOM_UTF8.decode('utf-8'))


def _size(n_bytes: int) -> str:
    return f'{n_bytes >> 20} MiB' if n_bytes >= 1 << 20 else f'{n_bytes} bytes'


def _clip(text: str) -> str:
    if len(text) <= MAX_MESSAGE_CHARACTERS:
        return text
    return text[:MAX_MESSAGE_CHARACTERS - 3] + '...'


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
    pattern: str | None = None         # a string's form, a regular expression it matches
    form: str = ''                     # that form in words, for the message


def validate(name: str, value: Any, specs: Mapping[str, ParameterSpec]) -> Any:
    """
    Return ``value`` checked against the spec of ``name``; raise `InvalidParameter`.

    ``specs`` is the node's schema (`controller.SPECS`, `mock.MOCK_SPECS`) by name.
    """
    spec = specs.get(name)
    if spec is None:
        raise InvalidParameter(
            f'unknown parameter {shown(name)}; known parameters: {", ".join(sorted(specs))}')
    default = spec.default
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise InvalidParameter(f'{name} must be true or false, got {shown(value)}')
        return value
    if isinstance(default, str):
        if not isinstance(value, str):
            raise InvalidParameter(f'{name} must be a string, got {shown(value)}')
        if spec.choices and value not in spec.choices:
            raise InvalidParameter(
                f'{name} must be one of {", ".join(spec.choices)}, got {shown(value)}')
        if spec.pattern is not None and not re.fullmatch(spec.pattern, value):
            raise InvalidParameter(f'{name} must be {spec.form}, got {shown(value)}')
        return value
    if isinstance(default, list):
        if not isinstance(value, (list, tuple)):
            raise InvalidParameter(f'{name} must be a list, got {shown(value)}')
        if spec.length is not None and len(value) != spec.length:
            raise InvalidParameter(
                f'{name} must have {spec.length} entries, got {len(value)}')
        if default and all(isinstance(x, str) for x in default):
            if not all(isinstance(x, str) for x in value):
                raise InvalidParameter(f'{name} must be a list of strings, got {shown(value)}')
            return list(value)
        return [_number(name, x, spec, float) for x in value]
    kind = int if isinstance(default, int) else float
    return _number(name, value, spec, kind)


def _number(name: str, value: Any, spec: ParameterSpec, kind: type) -> float | int:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidParameter(f'{name} must be a number, got {shown(value)}')
    if kind is int and int(value) != value:
        raise InvalidParameter(f'{name} must be an integer, got {shown(value)}')
    value = kind(value)
    if not math.isfinite(value):
        raise InvalidParameter(f'{name} must be finite, got {shown(value)}')
    if spec.lo is not None and spec.hi is not None and not spec.lo <= value <= spec.hi:
        raise InvalidParameter(
            f'{name} must be in [{spec.lo:g}, {spec.hi:g}], got {shown(value)}')
    if spec.positive and value <= 0:
        raise InvalidParameter(f'{name} must be > 0, got {shown(value)}')
    return value


__all__ = ['load_yaml', 'MAX_YAML_BYTES', 'ParameterSpec', 'read_text', 'ROS_PARAMETERS',
           'validate', 'WILDCARD', 'YamlLoader', 'YamlRefused']
