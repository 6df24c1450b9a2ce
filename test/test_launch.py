"""
launch/*.launch.py, parsed (the `launch` runtime is not installable here, so not imported).

Every package, executable, file and parameter a launch file names must exist: packages are
this one and robot_state_publisher, executables this package's console_scripts, files
under the repository (installed under share/ by setup.py), and parameter names in the
schema of the node they are given to.
"""

import ast
from pathlib import Path
import re

from baxter_constrained_ctrl.params import MOCK_SPECS, SPECS
import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = 'baxter_constrained_ctrl'
LAUNCH_FILES = sorted((ROOT / 'launch').glob('*.launch.py'))
OTHER_PACKAGES = {'robot_state_publisher': {'robot_state_publisher': {'robot_description'}}}
"""package -> executable -> the parameters it is given (robot_state_publisher's own)."""
SCHEMAS = {'controller_node': set(SPECS), 'mock_baxter': set(MOCK_SPECS)}
IMPORTS = {'os', 'launch', 'launch.actions', 'launch.substitutions', 'launch_ros.actions',
           'ament_index_python.packages'}


def console_scripts() -> set[str]:
    return set(re.findall(r"'(\w+) = baxter_constrained_ctrl", (ROOT / 'setup.py').read_text()))


def constant(node: ast.AST, names: dict[str, str]):
    """Return the value of a literal, a module-level name, or a share-relative path."""
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.Name) and node.id in names:
        return names[node.id]
    if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
            and node.func.attr == 'join'):
        parts = [constant(arg, names) for arg in node.args]
        return '/'.join(str(p) for p in parts)
    if (isinstance(node, ast.Call)
            and getattr(node.func, 'id', '') == 'get_package_share_directory'):
        return f'share:{constant(node.args[0], names)}'
    return None


def assignments(tree: ast.AST) -> dict[str, str]:
    """Return the names bound to strings or share paths, in the order the file binds them."""
    names: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and len(node.targets) == 1 \
                and isinstance(node.targets[0], ast.Name):
            value = constant(node.value, names)
            if isinstance(value, str):
                names[node.targets[0].id] = value
    return names


def nodes(tree: ast.AST):
    """Yield the keyword arguments of every ``Node(...)`` call."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', '') == 'Node':
            yield {k.arg: k.value for k in node.keywords}


def repo_file(path: str) -> Path:
    """Map ``share:<pkg>/sub/file`` to the file under the repository setup.py installs."""
    prefix = f'share:{PACKAGE}/'
    assert path.startswith(prefix), f'{path} is not under this package share directory'
    return ROOT / path[len(prefix):]


def test_there_are_the_demo_and_the_robot_launch_files():
    assert [p.name for p in LAUNCH_FILES] == ['baxter.launch.py', 'demo.launch.py']


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=lambda p: p.name)
def test_every_name_in_the_launch_file_exists(path):
    tree = ast.parse(path.read_text(), str(path))
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    imported |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert imported <= IMPORTS, f'unexpected imports {imported - IMPORTS}'
    assert any(isinstance(n, ast.FunctionDef) and n.name == 'generate_launch_description'
               for n in tree.body)
    names = assignments(tree)
    found = list(nodes(tree))
    assert found, 'no Node in the launch file'
    for node in found:
        package, executable = constant(node['package'], names), constant(node['executable'], names)
        if package == PACKAGE:
            assert executable in console_scripts(), f'{executable} is no console_script'
            schema = SCHEMAS[executable]
            assert constant(node['name'], names) == executable   # the parameter file's key
        else:
            assert package in OTHER_PACKAGES, f'unknown package {package}'
            assert executable in OTHER_PACKAGES[package], f'{package} has no {executable}'
            schema = OTHER_PACKAGES[package][executable]
        for entry in node['parameters'].elts if 'parameters' in node else []:
            if isinstance(entry, ast.Dict):
                keys = {constant(k, names) for k in entry.keys}
                assert keys <= schema, f'{executable}: unknown parameters {keys - schema}'
                continue
            file = repo_file(constant(entry, names))
            assert file.is_file(), f'{file} does not exist'
            document = yaml.safe_load(file.read_text())
            assert executable in document, f'{file.name} has no {executable} section'
            assert set(document[executable]['ros__parameters']) <= schema
    for call in ast.walk(tree):
        if isinstance(call, ast.Call) and getattr(call.func, 'id', '') == 'open':
            file = repo_file(constant(call.args[0], names))
            assert file.is_file(), f'{file} does not exist'


def test_setup_py_installs_the_launch_files_and_the_layout():
    setup = (ROOT / 'setup.py').read_text()
    assert "('share/' + PACKAGE + '/launch', glob('launch/*.launch.py'))" in setup
    assert "['doc/foxglove_layout.json']" in setup
