"""
ROS 2 parameter files: read, checked against both nodes' schemas, and written.

As ROS 2 reads them: top-level keys are node names or ``/**``, each mapping to
``{ros__parameters: {...}}``. The nodes and the offline tools read a file by the same
rules, so a file one refuses the other refuses too.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from .controller import ControllerConfig, SPECS
from .mock import MOCK_SPECS
from .schema import load_yaml, ParameterSpec, read_text, ROS_PARAMETERS, validate, WILDCARD
from ..errors import InvalidParameter, shown
from ..interface import CONTROLLER_NODE, MOCK_NODE, NODE_NAMES


def load_config(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None,
                node: str = CONTROLLER_NODE) -> ControllerConfig:
    """
    Read ``node: ros__parameters:`` from a YAML file, apply ``overrides``, validate.

    Raises `InvalidParameter` for a missing file, a bad layout, an unknown key or a bad
    value, naming the file and the key.
    """
    values: dict[str, Any] = {}
    if path is not None:
        values = dict(read_node_parameters(path, node))
    values.update(overrides or {})
    return ControllerConfig(values)


def read_node_parameters(path: str | Path, node: str = CONTROLLER_NODE) -> Mapping[str, Any]:
    """
    Return the ``ros__parameters`` of ``node`` in a ROS 2 parameter file, checked.

    The whole file is checked as `read_parameter_file` does; a file without a section for
    ``node`` (``node:``, ``/node:`` or ``/**:``) is refused, an empty one included.
    """
    path = Path(path)
    if node not in NODE_NAMES:
        raise InvalidParameter(f'unknown node {shown(node)}; known nodes: {", ".join(NODE_NAMES)}')
    nodes = read_parameter_file(path)
    if node not in nodes:
        found = f'it configures only {", ".join(nodes)}' if nodes else 'the file is empty'
        raise InvalidParameter(f'{path}: no {node} section ({found}); expected '
                               f'{node}: {{ros__parameters: {{...}}}}')
    return nodes[node]


def read_parameter_file(path: str | Path) -> dict[str, dict[str, Any]]:
    """
    Return ``{node: parameters}`` of a ROS 2 parameter file, every value checked.

    As ROS 2 reads it: top-level keys are node names (``controller_node``,
    ``/controller_node``, ``mock_baxter``, ``/mock_baxter``) or ``/**`` (every node), each
    mapping to ``{ros__parameters: {...}}``; later sections override earlier ones. An
    unknown node name, a section without ``ros__parameters``, an unknown parameter, a value
    out of its range or of another ROS type (``50`` for a floating-point parameter) raises
    `InvalidParameter` naming the file, the section and the key. ROS's own parameters
    (``use_sim_time``) are accepted and left out. An empty file gives ``{}``.
    """
    path = Path(path)
    document = _read_document(path)
    if document is None:
        return {}
    known = [name for node in NODE_NAMES for name in (node, f'/{node}')] + [WILDCARD]
    if not isinstance(document, dict):
        raise InvalidParameter(f'{path}: expected a mapping of node names ({", ".join(known)}) '
                               f'to {{ros__parameters: {{...}}}}, got {type(document).__name__}')
    nodes: dict[str, dict[str, Any]] = {}
    for key, section in document.items():
        if key not in known:
            raise InvalidParameter(f'{path}: unknown node name {shown(key)} at the top level; '
                                   f'known: {", ".join(known)}')
        parameters = _section_parameters(path, key, section)
        for node in (NODE_NAMES if key == WILDCARD else (key.lstrip('/'),)):
            specs = node_specs(node)
            checked = nodes.setdefault(node, {})
            where = f'{path}: {key}' + (f' (applied to {node})' if key == WILDCARD else '')
            for name, value in parameters.items():
                if name not in ROS_PARAMETERS:
                    checked[name] = _file_value(f'{where}: ', name, value, specs)
    return nodes


def _read_document(path: Path) -> Any:
    """Return the YAML document of ``path`` as ROS 2 types it; `InvalidParameter` if refused."""
    return load_yaml(read_text(path, 'parameter file'), str(path))


def node_specs(node: str) -> dict[str, ParameterSpec]:
    """Return the parameter schema of ``node`` (one of `NODE_NAMES`) by name."""
    return SPECS if node == CONTROLLER_NODE else MOCK_SPECS


def _section_parameters(path: Path, key: str, section: Any) -> dict[str, Any]:
    if not isinstance(section, dict) or 'ros__parameters' not in section or len(section) > 1:
        others = [shown(k) for k in list(section)[:8] if k != 'ros__parameters'] \
            if isinstance(section, dict) else []
        found = f'; found {", ".join(others)}' if others else f'; got {shown(section)}'
        raise InvalidParameter(f'{path}: {key} must map to {{ros__parameters: {{...}}}}{found}')
    parameters = section['ros__parameters']
    if parameters is None:
        return {}
    if not isinstance(parameters, dict):
        raise InvalidParameter(f'{path}: {key}: ros__parameters must map parameter names to '
                               f'values, got {shown(parameters)}')
    return parameters


def _file_value(where: str, name: Any, value: Any, specs: Mapping[str, ParameterSpec]) -> Any:
    """Check one value of a file: the schema, then ROS 2's typing (no int for a double)."""
    try:
        validate(name, value, specs)
    except InvalidParameter as exc:
        raise InvalidParameter(f'{where}{exc}') from None
    default = specs[name].default
    if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
        raise InvalidParameter(f'{where}{name}: {value} is an integer but {name} is a '
                               f'floating-point parameter, which ROS 2 refuses: write {value}.0')
    if isinstance(default, int) and not isinstance(default, bool) and isinstance(value, float):
        raise InvalidParameter(f'{where}{name}: {shown(value)} is a floating-point number but '
                               f'{name} is an integer parameter, which ROS 2 refuses: '
                               f'write {int(value)}')
    if (isinstance(default, list) and default and isinstance(default[0], float)
            and any(isinstance(x, int) and not isinstance(x, bool) for x in value)):
        fixed = shown([float(x) for x in value])
        raise InvalidParameter(f'{where}{name}: {shown(list(value))} holds integers but {name} '
                               'is a list of floating-point numbers, which ROS 2 refuses: write '
                               f'{fixed}')
    return value


def two_node_parameters(config_file: str | Path, controller_overrides: Mapping[str, Any] | None
                        = None, mock_overrides: Mapping[str, Any] | None = None
                        ) -> tuple[dict[str, Any], ControllerConfig]:
    """
    Return the parameter document both nodes of a run get, and the controller's settings.

    It is ``config_file`` with ``controller_overrides`` in the controller's section (typed
    as the schema types them: ROS 2 refuses ``0`` for a double) and the mock given the
    controller's command interface (``command_type``, the topic) and ``mock_overrides``.
    Both sections are checked against their schemas: a bad file or value is refused here,
    before any node starts.
    """
    path = Path(config_file)
    document = _read_document(path) or {}
    controller = {**read_node_parameters(path, CONTROLLER_NODE), **(controller_overrides or {})}
    config = load_config(None, controller)
    for name in controller_overrides or {}:
        value = config.values[name]
        controller[name] = list(value) if isinstance(value, tuple) else value
    mock = dict(read_parameter_file(path).get(MOCK_NODE, {}))
    mock.update(command_type=config.command_type, command_topic=config.resolved_command_topic,
                **(mock_overrides or {}))
    for name, value in mock.items():
        _file_value(f'{MOCK_NODE}: ', name, value, MOCK_SPECS)
    document[CONTROLLER_NODE] = {'ros__parameters': controller}
    document[MOCK_NODE] = {'ros__parameters': mock}
    return document, config


def parse_overrides(items: list[str] | None) -> dict[str, Any]:
    """Parse ``key=value`` strings (values in YAML syntax) from ``--set`` options."""
    overrides: dict[str, Any] = {}
    for item in items or []:
        key, sep, text = item.partition('=')
        if not sep or not key.strip():
            raise InvalidParameter(f'--set expects key=value, got {shown(item)}')
        overrides[key.strip()] = load_yaml(text, f'--set {shown(item)}: the value')
    return overrides


__all__ = ['load_config', 'node_specs', 'parse_overrides', 'read_node_parameters',
           'read_parameter_file', 'two_node_parameters']
