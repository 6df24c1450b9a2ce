"""
The package's layers, checked on its import graph (parsed, not run).

Each top-level module or subpackage sits on a layer; a module may import from its own
layer and the layers below, never above, and the module graph has no cycle. Only
``nodes/`` (and the command line above it) imports rclpy or ROS messages.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / 'baxter_constrained_ctrl'
LAYERS = (
    {'errors', 'interface', 'stats', 'resources'},     # names and plain helpers
    {'model', 'trajectory', 'report', 'task'},          # kinematics, paths, run reports, tasks
    {'params'},                                         # the parameter schema
    {'controllers'},                                    # closed form, QP, SQP
    {'factory', 'precompile'},                          # config -> core objects, kernels
    {'runtime'},                                        # the live loop, plants, timing
    {'bagtools'},                                       # bags: write, analyse, replay
    {'offline'},                                        # simulations, studies, benchmarks
    {'nodes'},                                          # the ROS shells
    {'cli', 'outputs', '__main__', '__init__'},         # the command line, the public API
)
ROS_MODULES = ('rclpy', 'std_msgs', 'sensor_msgs', 'geometry_msgs', 'diagnostic_msgs',
               'std_srvs', 'visualization_msgs', 'tf2_msgs', 'rosgraph_msgs',
               'baxter_core_msgs', 'builtin_interfaces', 'rcl_interfaces',
               'baxter_constrained_ctrl_msgs', 'action_msgs', 'unique_identifier_msgs')


def imported_modules(path: Path) -> set[str]:
    """Return the top-level names of every module ``path`` imports, at any depth."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name.split('.')[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split('.')[0])
    return names


def module_name(package: Path, path: Path) -> str:
    """Return ``path``'s dotted name inside ``package`` (a package is its ``__init__``)."""
    parts = path.with_suffix('').relative_to(package).parts
    if parts[-1] == '__init__' and len(parts) > 1:
        parts = parts[:-1]
    return '.'.join(parts)


def import_graph(package: Path) -> dict[str, set[str]]:
    """Return ``{module: modules of this package it imports}``, relative imports resolved."""
    modules = {module_name(package, p): p for p in package.rglob('*.py')}
    graph = {}
    for name, path in modules.items():
        is_package = path.name == '__init__.py'
        here = name.split('.') if is_package and name != '__init__' else name.split('.')[:-1]
        deps = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if not isinstance(node, ast.ImportFrom):
                continue
            if node.level:
                base = here[:len(here) - node.level + 1]
                target = base + (node.module.split('.') if node.module else [])
            elif node.module and node.module.split('.')[0] == package.name:
                target = node.module.split('.')[1:]
            else:
                continue
            for alias in node.names:          # `from . import x` may name a submodule
                full = '.'.join(target + [alias.name])
                deps.add(full if full in modules else '.'.join(target) or '__init__')
        graph[name] = {d for d in deps if d in modules and d != name}
    return graph


def layer_of(module: str) -> int:
    """Return the index in `LAYERS` of ``module``'s top-level unit."""
    top = module.split('.')[0]
    for index, units in enumerate(LAYERS):
        if top in units:
            return index
    raise AssertionError(f'{module} is on no layer: add {top!r} to LAYERS')


def upward_imports(graph: dict[str, set[str]]) -> list[str]:
    """Return every import of a module from a higher layer, as 'a -> b'."""
    return sorted(f'{a} -> {b}' for a, deps in graph.items() for b in deps
                  if layer_of(b) > layer_of(a))


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Return one cycle through each strongly connected group of modules (Tarjan)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                found.append(sorted(group))
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_no_module_imports_from_a_higher_layer():
    assert upward_imports(import_graph(PACKAGE)) == []


def test_the_import_graph_has_no_cycle():
    assert cycles(import_graph(PACKAGE)) == []


def test_every_module_is_on_a_layer():
    for module in import_graph(PACKAGE):
        layer_of(module)


def test_only_nodes_import_ros():
    offenders = {}
    for path in PACKAGE.rglob('*.py'):
        if path.relative_to(PACKAGE).parts[0] == 'nodes':
            continue
        ros = imported_modules(path) & set(ROS_MODULES)
        if ros:
            offenders[str(path.relative_to(PACKAGE))] = sorted(ros)
    assert offenders == {}


@pytest.fixture
def synthetic(tmp_path):
    """Build a small package with layered imports, for the rules to judge."""
    package = tmp_path / 'baxter_constrained_ctrl'
    for name in ('model', 'runtime', 'nodes'):
        (package / name).mkdir(parents=True)
        (package / name / '__init__.py').write_text('')
    (package / '__init__.py').write_text('')
    (package / 'errors.py').write_text('')
    (package / 'model' / 'kinematics.py').write_text('from ..errors import X\n')
    (package / 'runtime' / 'loop.py').write_text(
        'from ..model.kinematics import Y\nfrom . import other\n')
    (package / 'runtime' / 'other.py').write_text('')
    (package / 'nodes' / 'node.py').write_text('from ..runtime import loop\n')
    return package


def test_a_layered_tree_passes(synthetic):
    graph = import_graph(synthetic)
    assert graph['runtime.loop'] == {'model.kinematics', 'runtime.other'}
    assert graph['nodes.node'] == {'runtime.loop'}
    assert upward_imports(graph) == [] and cycles(graph) == []


def test_an_upward_import_fails(synthetic):
    # the model reaching up into the live loop, inside a function as much as at the top
    (synthetic / 'model' / 'kinematics.py').write_text(
        'def f():\n    from ..runtime.loop import Z\n')
    assert upward_imports(import_graph(synthetic)) == ['model.kinematics -> runtime.loop']


def test_an_absolute_upward_import_fails(synthetic):
    (synthetic / 'errors.py').write_text('from baxter_constrained_ctrl.nodes.node import N\n')
    assert upward_imports(import_graph(synthetic)) == ['errors -> nodes.node']


def test_a_cycle_within_a_layer_fails(synthetic):
    (synthetic / 'runtime' / 'other.py').write_text('from .loop import L\n')
    assert cycles(import_graph(synthetic)) == [['runtime.loop', 'runtime.other']]


def test_the_rule_sees_an_import_inside_a_function(tmp_path):
    module = tmp_path / 'm.py'
    module.write_text('def f():\n    from rclpy.node import Node\n    import numpy\n')
    assert imported_modules(module) == {'rclpy', 'numpy'}


def test_nodes_do_import_rclpy():
    # the rule is not vacuous: the node modules are found and parsed
    assert 'rclpy' in imported_modules(PACKAGE / 'nodes' / 'controller_node.py')
