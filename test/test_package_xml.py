"""
package.xml: every dependency is a rosdep key, and every import of the package is covered.

rosdep's database cannot be reached from the tests (they never touch the network), so the
keys are checked against the lists below, copied from ros/rosdistro at commit 8468e88ccd
(2026-08-22): ROS_JAZZY from ``jazzy/distribution.yaml`` (released packages),
SYSTEM_KEYS from ``rosdep/python.yaml`` (``python3-...`` apt keys and ``python3-...-pip``
pip keys). Add a key here only after finding it there. baxter_core_msgs and
baxter_constrained_ctrl_msgs are the keys that are not in rosdistro: they are built in the
workspace (README, "Install").
"""

import ast
from pathlib import Path
import sys
import xml.etree.ElementTree as ElementTree

ROOT = Path(__file__).resolve().parent.parent
ROS_JAZZY = {
    'action_msgs', 'ament_flake8', 'ament_index_python', 'ament_pep257', 'builtin_interfaces',
    'diagnostic_msgs', 'geometry_msgs', 'launch', 'launch_ros', 'pinocchio', 'rcl_interfaces',
    'rclpy', 'robot_state_publisher', 'rosgraph_msgs', 'sensor_msgs', 'std_msgs', 'std_srvs',
    'tf2_msgs', 'visualization_msgs',
}
SYSTEM_KEYS = {
    'python3-hypothesis', 'python3-matplotlib', 'python3-mujoco-pip', 'python3-numba',
    'python3-numpy', 'python3-pandas', 'python3-pytest', 'python3-rosbags-pip',
    'python3-scipy', 'python3-yaml',
}
WORKSPACE_KEYS = {'baxter_core_msgs', 'baxter_constrained_ctrl_msgs'}
PYPI_ONLY = {'osqp', 'mcap', 'mcap_ros2', 'viser', 'dask', 'distributed', 'pyarrow', 'ruckig'}
"""Imports with no rosdep key (checked absent from rosdep/python.yaml): README names them."""
IMPORT_KEYS = {
    'numpy': 'python3-numpy', 'numba': 'python3-numba', 'scipy': 'python3-scipy',
    'yaml': 'python3-yaml', 'matplotlib': 'python3-matplotlib', 'mujoco': 'python3-mujoco-pip',
    'rosbags': 'python3-rosbags-pip', 'pinocchio': 'pinocchio',
}
"""Python module -> the rosdep key that provides it, where the names differ."""
LOCAL = {'baxter_constrained_ctrl', 'realtime'}   # the package; runtime/floor.py run as a script


def dependencies(*tags: str) -> list[str]:
    root = ElementTree.parse(ROOT / 'package.xml').getroot()
    return [element.text.strip() for tag in tags for element in root.iter(tag)]


def runtime_imports() -> set[str]:
    names = set()
    for path in (ROOT / 'baxter_constrained_ctrl').rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names.update(alias.name.split('.')[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split('.')[0])
    return names - set(sys.stdlib_module_names) - LOCAL


def test_every_key_is_a_known_rosdep_key():
    keys = dependencies('depend', 'exec_depend', 'build_depend', 'test_depend')
    unknown = [k for k in keys if k not in ROS_JAZZY | SYSTEM_KEYS | WORKSPACE_KEYS]
    assert not unknown, (f'package.xml keys rosdep cannot resolve on Jazzy: {unknown}; a '
                         'PyPI-only dependency goes in setup.py and the README instead')
    assert len(keys) == len(set(keys)), 'a key is listed twice'


def test_every_runtime_import_is_in_package_xml_or_documented_as_pypi_only():
    keys = set(dependencies('depend', 'exec_depend'))
    readme = (ROOT / 'README.md').read_text()
    for module in sorted(runtime_imports()):
        if module in PYPI_ONLY:
            assert f'`{module}`' in readme or f'`{module.replace("_", "-")}' in readme, (
                f'{module} is PyPI-only: the README must name it')
            continue
        key = IMPORT_KEYS.get(module, module)
        assert key in keys, f'the package imports {module}: package.xml needs <exec_depend>{key}'


def test_pypi_only_dependencies_are_in_setup_py():
    setup = (ROOT / 'setup.py').read_text()
    for name in ('osqp', 'mcap', 'mcap-ros2-support', 'viser'):
        assert f"'{name}" in setup, name
