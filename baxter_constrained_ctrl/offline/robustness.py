"""
``baxter_ctrl robustness``: both controllers, two configurations, three plants, one table.

The matrix {closed_form, qp} x {config/controller.yaml, config/paper.yaml} x
{synchronous kinematic (`simulate`), kinematic on its own 100 Hz clock with 2 ms latency,
dynamic (MuJoCo) with 2 ms latency (`simulate_plant`)}, each on the configuration's
trajectory (the paper's 40 s figure-8 in both files). Every figure is computed from the
states the plant reached. Runs go to ``jobs`` processes; progress is one line per run.
"""

from __future__ import annotations

from concurrent.futures import as_completed, ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
import sys
from typing import Callable, Iterable

from .closed_loop import PlantTiming, simulate_plant
from .simulation import simulate
from ..interface import SIMULATION_PLANTS, SYNCHRONOUS
from ..params import load_config
from ..resources import config_path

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


def run_case(case: Case, timing: PlantTiming = PlantTiming()) -> dict:
    """Run one cell; return its row (the report's summary plus the cell's names)."""
    path = Path(case.config)
    config = load_config(path if path.exists() else config_path(case.config))
    if case.plant == SYNCHRONOUS:
        report = simulate(config, case.controller)
    else:
        report = simulate_plant(config, case.controller, case.plant, timing)
    return {'controller': case.controller, 'config': case.config, 'plant': case.plant,
            **report.summary()}


def run_matrix(matrix: list[Case], jobs: int = 1, timing: PlantTiming = PlantTiming(),
               progress: Callable[[int, int, dict], None] | None = None) -> list[dict]:
    """Run every cell (in ``jobs`` processes); return the rows in ``matrix`` order."""
    rows: list[dict | None] = [None] * len(matrix)
    jobs = max(1, min(jobs, len(matrix)))
    if jobs == 1:
        for i, case in enumerate(matrix):
            rows[i] = run_case(case, timing)
            if progress:
                progress(i + 1, len(matrix), rows[i])
        return rows
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(run_case, case, timing): i for i, case in enumerate(matrix)}
        done = 0
        for future in as_completed(futures):
            rows[futures[future]] = future.result()
            done += 1
            if progress:
                progress(done, len(matrix), rows[futures[future]])
    return rows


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
