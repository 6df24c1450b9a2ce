"""
Locate the package's shared data (URDF, configs) both when colcon- and pip-installed.

A colcon (ament_python) install puts the data in ``<prefix>/share/baxter_constrained_ctrl``,
found through the ament index. A pip install (editable or not) of this repository keeps
the data beside the package sources; the source checkout is the fallback.
"""

from __future__ import annotations

from pathlib import Path

from .errors import ModelError

PACKAGE_NAME = 'baxter_constrained_ctrl'
DEFAULT_URDF = 'baxter_right_arm.urdf'


def share_directory() -> Path:
    """
    Return the directory that holds ``urdf/`` and ``config/``.

    Order: the ament index (a colcon or apt install), then the source tree this module
    lives in (a pip editable install or a plain checkout).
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
    if (source_root / 'urdf' / DEFAULT_URDF).is_file():
        return source_root
    raise ModelError(
        f'cannot find the share directory of {PACKAGE_NAME}: not in the ament index '
        f'(AMENT_PREFIX_PATH) and no urdf/{DEFAULT_URDF} beside {source_root}')


def urdf_path(name: str = DEFAULT_URDF) -> Path:
    """Return the path of a URDF shipped in ``urdf/``."""
    return share_directory() / 'urdf' / name


def config_path(name: str) -> Path:
    """Return the path of a YAML file shipped in ``config/`` (``name`` with or without .yaml)."""
    if not name.endswith('.yaml'):
        name = name + '.yaml'
    return share_directory() / 'config' / name
