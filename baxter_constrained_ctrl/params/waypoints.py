"""
Waypoint files (parameter ``waypoints_file``): rows of ``t, x, y, z``, read by the file rules.

CSV (a header row optional) or YAML (a list of ``[t, x, y, z]`` rows or of ``{t: ...,
position: [x, y, z]}``, at the top or under ``waypoints:``), UTF-8 (`schema.read_text`),
YAML by the package's rules (`schema.load_yaml`), at most `MAX_WAYPOINTS` rows. The
controller reads the file once, when it starts; a run's start only moves the path to
where the tool is (`trajectory.Waypoints.moved_to`).
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .schema import load_yaml, read_text
from ..errors import InvalidParameter, shown

MAX_WAYPOINTS = 100_000
"""Rows a waypoints file may hold: 1000 s at 100 rows a second."""
MAX_WAYPOINT_FILE_BYTES = 8 << 20
"""A waypoints file is at most 8 MiB (`MAX_WAYPOINTS` rows of 80 characters)."""


class WaypointTable(NamedTuple):
    """The rows of a waypoints file: times [s], shape (n,), and offsets [m], shape (n, 3)."""

    times_s: np.ndarray
    offsets_m: np.ndarray


def read_waypoints(path: str | Path) -> WaypointTable:
    """
    Return the rows of a CSV or YAML waypoints file; `InvalidParameter` naming the file.

    Refused: a file that cannot be read, is not UTF-8 or is larger than
    `MAX_WAYPOINT_FILE_BYTES`, more than `MAX_WAYPOINTS` rows, rows that are not four
    numbers.
    """
    path = Path(path)
    try:
        size = path.stat().st_size
    except OSError:
        size = 0                                  # read_text says why it cannot be read
    if size > MAX_WAYPOINT_FILE_BYTES:
        raise InvalidParameter(f'waypoints file {path} is {size / (1 << 20):.1f} MiB; a '
                               f'waypoints file holds at most {MAX_WAYPOINTS} rows, in at most '
                               f'{MAX_WAYPOINT_FILE_BYTES >> 20} MiB')
    text = read_text(path, 'waypoints file', MAX_WAYPOINT_FILE_BYTES,
                     'a text file of waypoints (rows of t, x, y, z)')
    if path.suffix.lower() in ('.yaml', '.yml'):
        rows = _yaml_rows(path, load_yaml(text, str(path)))
    else:
        rows = [r for r in csv.reader(text.splitlines()) if r and r[0].strip()]
        if rows and not _is_number(rows[0][0]):
            rows = rows[1:]                       # the header
    if len(rows) > MAX_WAYPOINTS:
        raise InvalidParameter(f'{path} holds {len(rows)} waypoints; a waypoints file holds '
                               f'at most {MAX_WAYPOINTS} rows')
    try:
        table = np.array(rows, dtype=float)
    except (ValueError, TypeError) as exc:
        raise InvalidParameter(f'{path}: waypoints must be rows of t, x, y, z '
                               f'({shown(str(exc))})') from None
    if table.ndim != 2 or table.shape[1] != 4:
        raise InvalidParameter(f'{path}: waypoints must be rows of t, x, y, z')
    return WaypointTable(table[:, 0].copy(), table[:, 1:].copy())


def _yaml_rows(path: Path, document: Any) -> list:
    rows = document.get('waypoints', document) if isinstance(document, dict) else document
    if not isinstance(rows, list):
        raise InvalidParameter(f'{path}: waypoints must be a list of rows of t, x, y, z, got '
                               f'{shown(rows)}')
    form = '[t, x, y, z] or {t: ..., position: [x, y, z]}'
    try:
        return [[r['t'], *r['position']] if isinstance(r, dict) else r for r in rows]
    except KeyError as exc:
        raise InvalidParameter(f'{path}: a waypoint must be {form}; one has no '
                               f'{shown(exc.args[0])}') from None
    except TypeError:
        raise InvalidParameter(f'{path}: a waypoint must be {form}') from None


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


__all__ = ['MAX_WAYPOINT_FILE_BYTES', 'MAX_WAYPOINTS', 'read_waypoints', 'WaypointTable']
