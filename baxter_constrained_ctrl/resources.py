"""
Locate the package's shared data (URDF, configs, launch files, Foxglove layout), installed or not.

A colcon (ament_python) install puts the data in ``<prefix>/share/baxter_constrained_ctrl``,
found through the ament index. An editable pip install keeps the data beside the package
sources (the source checkout); a regular one puts it in ``<venv>/share/`` (``sys.prefix``).
"""

from __future__ import annotations

from pathlib import Path
import sys

from .errors import ModelError

PACKAGE_NAME = 'baxter_constrained_ctrl'
DEFAULT_URDF = 'baxter_right_arm.urdf'


def share_directory() -> Path:
    """
    Return the directory that holds ``urdf/`` and ``config/``.

    Order: the ament index (a colcon or apt install), the source tree this module lives
    in (a pip editable install or a plain checkout), then ``sys.prefix/share`` (a regular
    pip install, where it puts ``data_files``).
    """
    try:
        from ament_index_python.packages import (
            get_package_share_directory, PackageNotFoundError)
        try:
            share = Path(get_package_share_directory(PACKAGE_NAME))
            if (share / 'urdf' / DEFAULT_URDF).is_file():
                return share
        except (PackageNotFoundError, ValueError, LookupError, OSError):
            pass
    except ImportError:
        pass
    source_root = Path(__file__).resolve().parent.parent
    pip_share = Path(sys.prefix) / 'share' / PACKAGE_NAME
    for share in (source_root, pip_share):
        if (share / 'urdf' / DEFAULT_URDF).is_file():
            return share
    raise ModelError(
        f'cannot find the share directory of {PACKAGE_NAME}: not in the ament index '
        f'(AMENT_PREFIX_PATH) and no urdf/{DEFAULT_URDF} beside {source_root} nor in '
        f'{pip_share}')


def urdf_path(name: str = DEFAULT_URDF) -> Path:
    """Return the path of a URDF shipped in ``urdf/``."""
    return share_directory() / 'urdf' / name


def config_path(name: str) -> Path:
    """Return the path of a YAML file shipped in ``config/`` (``name`` with or without .yaml)."""
    if not name.endswith('.yaml'):
        name = name + '.yaml'
    return share_directory() / 'config' / name


FOXGLOVE_LAYOUT = 'foxglove_layout.json'


def doc_path(name: str) -> Path:
    """Return the path of a file shipped in ``doc/`` (installed in ``share/<pkg>/doc/``)."""
    return share_directory() / 'doc' / name


def foxglove_layout_path() -> Path:
    """Return the path of the Foxglove layout that `baxter_ctrl export` points to."""
    return doc_path(FOXGLOVE_LAYOUT)
