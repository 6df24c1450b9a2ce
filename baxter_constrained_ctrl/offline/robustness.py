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

from dataclasses import dataclass, replace
from pathlib import Path
import sys
from typing import Callable, Iterable

from .closed_loop import PlantTiming
from .study import DaskEngine, expand, load_spec, run_study, SerialEngine, StudySpec
from .study.run import raise_for_failures, RunFailed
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
           ('fallbacks', 'fallbacks', 'd'), ('fallback_switches', 'chatter', 'd'),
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


LATENCY_RATES_HZ = (100.0, 500.0)
LATENCY_PLANTS = ('kinematic', 'dynamic')
STATE_LATENCY_PERIODS = 3
"""Joint-state latency of the latency axis, in control periods."""
STATE_JITTER_S = 0.002
COMMAND_LATENCY_PERIODS = 1
"""Command delivery delay of the latency axis' delayed rows, in control periods."""
COMMAND_JITTER_S = 0.002
LATENCY_COLUMNS = (('max_abs_error_after_settle_mm', 'max e after 1 s [mm]', '.3f'),
                   ('rms_error_mm', 'rms e [mm]', '.3f'),
                   ('max_constraint_error_mm', 'max g [mm]', '.3f'),
                   ('fallbacks', 'fallbacks', 'd'),
                   ('fallback_switches', 'chatter', 'd'))


@dataclass(frozen=True)
class LatencyCase:
    """One row of the latency axis: control rate [Hz], plant, command delivery delayed."""

    rate_hz: float
    plant: str
    command_delayed: bool
    controller: str = 'qp'
    config: str = 'controller.yaml'

    def timing(self, seed: int = 0) -> PlantTiming:
        """Return the plant timing of the row (joint states at the control rate)."""
        T = 1.0 / self.rate_hz
        return PlantTiming(
            publish_rate_hz=self.rate_hz, latency_s=STATE_LATENCY_PERIODS * T,
            jitter_s=STATE_JITTER_S,
            command_latency_s=COMMAND_LATENCY_PERIODS * T if self.command_delayed else 0.0,
            command_jitter_s=COMMAND_JITTER_S if self.command_delayed else 0.0, seed=seed)


def latency_cases(controllers: Iterable[str] = ('qp',),
                  configs: Iterable[str] = ('controller.yaml',),
                  rates_hz: Iterable[float] = LATENCY_RATES_HZ,
                  plants: Iterable[str] = LATENCY_PLANTS) -> list[LatencyCase]:
    """Return the latency axis' rows in table order."""
    return [LatencyCase(rate, plant, delayed, controller, config)
            for config in configs for controller in controllers for rate in rates_hz
            for delayed in (False, True) for plant in plants]


def run_latency_axis(rows: list[LatencyCase], jobs: int = 1, seed: int = 0,
                     progress: Callable[[int, int, dict], None] | None = None) -> list[dict]:
    """
    Run every row of the latency axis (on ``jobs`` Dask workers); rows in ``rows`` order.

    Each row is its names, its timing and its report's summary. Every run's configuration
    is checked before the first one starts; a run that raises raises `RunFailed`.
    """
    runs = []
    for case in rows:
        timing = case.timing(seed)
        spec = load_spec({'config': case.config, 'rate_hz': case.rate_hz,
                          'grid': {'controller': [case.controller]}, 'plants': [case.plant],
                          'plant': {key: [getattr(timing, name)]
                                    for key, name in TIMING_KEYS.items()},
                          'seeds': [seed]})
        runs.append(replace(expand(spec)[0], run=len(runs)))
    engine = SerialEngine() if jobs <= 1 else DaskEngine(workers=min(jobs, len(runs)))
    out: dict[int, dict] = {}
    with engine:
        for result in engine.run(runs):
            case = rows[result.run]
            if result.error is not None:
                raise RunFailed(f'latency row {case} failed: {result.error}')
            timing = case.timing(seed)
            out[result.run] = {
                'controller': case.controller, 'config': case.config, 'plant': case.plant,
                'rate_hz': case.rate_hz, 'latency_ms': 1e3 * timing.latency_s,
                'jitter_ms': 1e3 * timing.jitter_s,
                'command_latency_ms': 1e3 * timing.command_latency_s,
                'command_jitter_ms': 1e3 * timing.command_jitter_s, **result.summary}
            if progress is not None:
                progress(len(out), len(runs), out[result.run])
    return [out[i] for i in range(len(runs))]


def format_latency_table(rows: list[dict]) -> str:
    """Return the latency axis' rows as a Markdown table."""
    head = ['config', 'controller', 'rate [Hz]', 'plant', 'joint states late [ms]',
            'commands late [ms]'] + [title for _, title, _ in LATENCY_COLUMNS]
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for row in rows:
        cells = [row['config'], row['controller'], f'{row["rate_hz"]:g}', row['plant'],
                 f'{row["latency_ms"]:g} + U(0, {row["jitter_ms"]:g})',
                 (f'{row["command_latency_ms"]:g} + U(0, {row["command_jitter_ms"]:g})'
                  if row['command_latency_ms'] or row['command_jitter_ms'] else '0')]
        cells += [format(row[key], fmt) for key, _, fmt in LATENCY_COLUMNS]
        lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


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
    where = (f' {row["rate_hz"]:g} Hz, commands {row["command_latency_ms"]:g} ms late'
             if 'rate_hz' in row else '')
    print(f'[{done}/{total}] {row["config"]} {row["controller"]} {row["plant"]}{where}: '
          f'max e {row["max_abs_error_mm"]:.3f} mm, max g '
          f'{row["max_constraint_error_mm"]:.3f} mm, chatter {row["fallback_switches"]}',
          file=sys.stderr, flush=True)
