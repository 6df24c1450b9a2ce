"""
A study's directory: ``spec.yaml`` as run, one Parquet part per finished run, the table.

Each finished run is written at once as ``parts/run-NNNNNN.parquet`` (to a temporary
name, then renamed: a part is either whole or absent, even after a SIGKILL). When the
study ends the parts are gathered into ``results.parquet`` (one row per run, in design
order) and removed. `load_results` reads both, so a study that was killed mid-way is read
like a finished one, and ``--resume`` runs only the runs no part or row holds.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
import shutil
from typing import Any, Iterable, Mapping

import yaml

from .spec import InvalidSpec
from ...errors import BaxterCtrlError
from ...params.schema import load_yaml, read_text


class UnwritableOutput(BaxterCtrlError):
    """The study directory cannot be created or written (found before any run)."""


RESULTS = 'results.parquet'
SPEC = 'spec.yaml'
PARTS = 'parts'


def _table(rows: list[Mapping[str, Any]]):
    """Return the rows as a table; a column a row lacks (a failed run's report) is null."""
    import pyarrow as pa
    columns = columns_of(rows)
    return pa.Table.from_pylist([{c: row.get(c) for c in columns} for row in rows])


def _write_atomic(table, path: Path) -> None:
    import pyarrow.parquet as pq
    tmp = path.with_name(f'.{path.name}.{os.getpid()}.tmp')
    pq.write_table(table, tmp)
    os.replace(tmp, path)


class ResultStore:
    """The rows of one study in ``directory``; `add` writes a row as its run finishes."""

    directory: Path
    parts: Path
    created: bool
    """`begin` made the directory (`abandon` then removes it)."""

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)
        self.parts = self.directory / PARTS
        self.created = False

    def begin(self, spec: Mapping[str, Any], resume: bool) -> set[int]:
        """
        Create or reopen the directory for ``spec``; return the runs already finished.

        A directory holding a study is refused unless ``resume``, and a resumed one must
        hold the same spec.
        """
        spec_file = self.directory / SPEC
        if spec_file.exists():
            if not resume:
                raise InvalidSpec(f'{self.directory} holds a study already; --resume finishes '
                                  'it, or give a new --out directory')
            held = load_yaml(read_text(spec_file, 'study spec'), str(spec_file))
            if held != dict(spec):
                keys = sorted(k for k in set(held or {}) | set(spec)
                              if (held or {}).get(k) != spec.get(k))
                raise InvalidSpec(f'{spec_file} is another study (it differs in '
                                  f'{", ".join(keys)}); --resume runs the spec it holds')
            return self.finished_runs()
        if resume:
            raise InvalidSpec(f'--resume: {spec_file} does not exist; nothing to resume')
        if self.directory.is_dir() and any(self.directory.iterdir()):
            raise InvalidSpec(f'{self.directory} is not empty and holds no study; give a new '
                              'or empty directory')
        self.created = not self.directory.exists()
        tmp = spec_file.with_name('.spec.yaml.tmp')
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            tmp.write_text(yaml.safe_dump(dict(spec), sort_keys=False))
            os.replace(tmp, spec_file)
        except OSError as exc:
            raise UnwritableOutput(f'--out {self.directory}: cannot write the study there '
                                   f'({exc.strerror})') from None
        return set()

    def abandon(self) -> None:
        """Undo `begin` of a new study that ran nothing: spec.yaml, and DIR if it made it."""
        (self.directory / SPEC).unlink(missing_ok=True)
        if self.created:
            try:
                self.directory.rmdir()
            except OSError:
                pass

    def add(self, row: Mapping[str, Any]) -> None:
        """Write one finished run's row (atomically, as its own part)."""
        self.parts.mkdir(parents=True, exist_ok=True)
        _write_atomic(_table([row]), self.parts / f'run-{row["run"]:06d}.parquet')

    def finished_runs(self) -> set[int]:
        """Return the ``run`` of every row written so far."""
        return {row['run'] for row in load_results(self.directory)}

    def gather(self) -> Path:
        """Write every row into ``results.parquet`` (design order); remove the parts."""
        rows = load_results(self.directory)
        path = self.directory / RESULTS
        _write_atomic(_table(rows), path)
        if self.parts.exists():
            shutil.rmtree(self.parts)
        return path


def load_results(directory: str | Path) -> list[dict[str, Any]]:
    """Return the rows of a study directory (gathered and parts), one per run, by ``run``."""
    import pyarrow.parquet as pq
    directory = Path(directory)
    files = [directory / RESULTS] if (directory / RESULTS).is_file() else []
    parts = directory / PARTS
    if parts.is_dir():
        files += sorted(p for p in parts.glob('run-*.parquet'))
    rows: dict[int, dict[str, Any]] = {}
    for path in files:
        for row in pq.read_table(path).to_pylist():
            rows[row['run']] = row
    return [rows[k] for k in sorted(rows)]


def load_spec_as_run(directory: str | Path) -> dict[str, Any]:
    """Return the ``spec.yaml`` a study directory holds."""
    path = Path(directory) / SPEC
    if not path.is_file():
        raise InvalidSpec(f'{directory} holds no study ({path} does not exist)')
    return load_yaml(read_text(path, 'study spec'), str(path))


def is_nan(value: Any) -> bool:
    """Return True for None and NaN (a run without that figure)."""
    return value is None or (isinstance(value, float) and math.isnan(value))


def columns_of(rows: Iterable[Mapping[str, Any]]) -> list[str]:
    """Return the union of the rows' columns, in first-seen order."""
    out: dict[str, None] = {}
    for row in rows:
        out.update(dict.fromkeys(row))
    return list(out)
