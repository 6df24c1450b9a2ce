"""
``baxter_ctrl robustness``: both controllers, two configurations, three plants, one table.

The matrix {closed_form, qp} x {config/controller.yaml, config/paper.yaml} x
{synchronous kinematic (`simulate`), kinematic on its own 100 Hz clock with 2 ms latency,
dynamic (MuJoCo) with 2 ms latency (`simulate_plant`)}, each on the configuration's
trajectory (the paper's 40 s figure-8 in both files). Every figure is computed from the
states the plant reached. The matrix is a study (`study.run_study`) on ``jobs`` Dask
workers; progress is one line per run.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
import sys
from typing import Callable, Iterable

from .closed_loop import PlantTiming
from .study import DaskEngine, load_spec, run_study, SerialEngine, StudySpec
from .study.run import raise_for_failures
from .study.spec import TIMING_KEYS
from ..interface import SIMULATION_PLANTS

CONTROLLERS = ('closed_form', 'qp')
CONFIGS = ('controller.yaml', 'paper.yaml')
PLANT_ROWS = SIMULATION_PLANTS
COLUMNS = (('max_abs_error_mm', 'max e [mm]', '.3f'),
           ('max_abs_error_after_settle_mm', 'max e after 1 s', '.3f'),
           ('rms_error_mm', 'rms e [mm]', '.3f'),
           ('max_constraint_error_mm', 'max g [mm]', '.3f'),
           ('max_actual_constraint_velocity_mm_s', 'max n.v_C [mm/s]', '.3g'),
           ('speed_box_fraction', 'box', '.3f'),
           ('speed_box_fraction_after_settle', 'box>1s', '.3f'),
           ('fallbacks', 'fallbacks', 'd'),
           ('W_M', 'W_M', '.4f'), ('W_C', 'W_C', '.2f'))


@dataclass(frozen=True)
class Case:
    """One cell of the matrix."""

    controller: str
    config: str
    plant: str


def cases(controllers: Iterable[str] = CONTROLLERS, configs: Iterable[str] = CONFIGS,
          plants: Iterable[str] = PLANT_ROWS) -> list[Case]:
    """Return the matrix's cells in table order."""
    return [Case(c, f, p) for f in configs for c in controllers for p in plants]


def matrix_spec(matrix: list[Case], timing: PlantTiming = PlantTiming()) -> StudySpec:
    """Return the matrix as a study: configs x controllers x plants at one plant timing."""
    def unique(values):
        return list(dict.fromkeys(values))
    return load_spec({
        'config': unique(c.config for c in matrix),
        'grid': {'controller': unique(c.controller for c in matrix)},
        'plants': unique(c.plant for c in matrix),
        'plant': {key: [getattr(timing, name)] for key, name in TIMING_KEYS.items()},
        'seeds': [timing.seed]})


def run_matrix(matrix: list[Case], jobs: int = 1, timing: PlantTiming = PlantTiming(),
               progress: Callable[[int, int, dict], None] | None = None,
               out: str | Path | None = None) -> list[dict]:
    """
    Run every cell (on ``jobs`` Dask workers; 1: in this process); rows in ``matrix`` order.

    Each row is the cell's names and its report's summary. ``out``: also keep the runs
    as a study directory (``results.parquet``, ``spec.yaml``).
    """
    spec = matrix_spec(matrix, timing)
    given = list(dict.fromkeys(c.config for c in matrix))
    as_run = dict(zip(given, spec.configs))    # a path given relative is run absolute
    names = {(as_run[c.config], c.controller, c.plant): c for c in matrix}
    rows: dict[Case, dict] = {}

    def row_of(result) -> dict:
        s = result.settings
        case = names[(s['config'], s['controller'], s['plant'])]
        row = {'controller': case.controller, 'config': case.config, 'plant': case.plant,
               **(result.summary or {})}
        if result.summary is not None:
            rows[case] = row
        return row

    def count(result) -> None:
        row = row_of(result)
        if progress is not None and result.summary is not None:
            progress(len(rows), len(names), row)
    engine = SerialEngine() if jobs <= 1 else DaskEngine(workers=jobs)
    study = run_study(spec, out, engine, progress=count)
    raise_for_failures(study)
    return [rows[case] for case in matrix]


def format_table(rows: list[dict]) -> str:
    """Return the rows as a Markdown table."""
    head = ['config', 'controller', 'plant'] + [title for _, title, _ in COLUMNS]
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for row in rows:
        cells = [row['config'], row['controller'], row['plant']]
        cells += [format(row[key], fmt) for key, _, fmt in COLUMNS]
        lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def print_progress(done: int, total: int, row: dict) -> None:
    """One line per finished run on stderr."""
    print(f'[{done}/{total}] {row["config"]} {row["controller"]} {row["plant"]}: '
          f'max e {row["max_abs_error_mm"]:.3f} mm, max g '
          f'{row["max_constraint_error_mm"]:.3f} mm', file=sys.stderr, flush=True)
