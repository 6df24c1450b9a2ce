"""
A spec's runs: the full factorial of its grid(s), crossed with its sample, per plant.

`expand` returns one `RunCase` per run, in a fixed order (config, grid point, sample
point, plant, timing, seed), each with its configuration built and validated, so that a
bad combination (``constraint_kp T >= 1``, a run shorter than a period) is refused before
anything runs. The synchronous plant has no clock and draws nothing at random: it runs
once per setting, with no timing and no seed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import itertools
from typing import Any, Iterator, Mapping
import warnings

import numpy as np

from .spec import InvalidSpec, MAX_RUNS, Sample, SCHEMA, StudySpec, TIMING_KEYS
from ..closed_loop import PlantTiming
from ..simulation import control_steps
from ...errors import InvalidParameter
from ...interface import SYNCHRONOUS
from ...params import ControllerConfig, load_config

DELTA_TOLERANCE = 0.05
"""Default error bound: a run holds it when its settled max |e| <= (1 + this) delta."""
TIMING_COLUMNS = tuple(f for f in PlantTiming.__dataclass_fields__ if f != 'seed')


@dataclass(frozen=True)
class RunCase:
    """One run: its index in the design, configuration, plant, timing and row columns."""

    run: int
    config: ControllerConfig = field(repr=False)
    plant: str
    timing: PlantTiming | None
    settings: Mapping[str, Any]
    """The row's design columns: ``config``, the varied parameters, plant, timing, seed."""


def design_points(spec: StudySpec) -> list[dict[str, Any]]:
    """Return the parameter settings of the design: grid points x sample points."""
    grid_points: list[dict[str, Any]] = [{}]
    if spec.grids:
        grid_points = [dict(zip(grid, values)) for grid in spec.grids
                       for values in itertools.product(*grid.values())]
    sample_points = sample_design(spec.sample) if spec.sample is not None else [{}]
    return [{**g, **s} for g in grid_points for s in sample_points]


def sample_design(sample: Sample) -> list[dict[str, Any]]:
    """Return ``sample.n`` points of ``sample.method`` over its ranges (seeded)."""
    from scipy.stats import qmc
    d = len(sample.ranges)
    if sample.method == 'sobol':
        with warnings.catch_warnings():        # balance is best at 2^m points, not required
            warnings.simplefilter('ignore')
            unit = qmc.Sobol(d, scramble=True, seed=sample.seed).random(sample.n)
    elif sample.method == 'lhs':
        unit = qmc.LatinHypercube(d, seed=sample.seed).random(sample.n)
    else:
        unit = np.random.default_rng(sample.seed).random((sample.n, d))
    points = []
    for row in unit:
        point = {}
        for (name, (lo, hi)), u in zip(sample.ranges.items(), row):
            value = lo + float(u) * (hi - lo)
            point[name] = int(round(value)) if isinstance(SCHEMA[name].default, int) \
                else float(value)
        points.append(point)
    return points


def timing_levels(spec: StudySpec) -> list[dict[str, float]]:
    """Return the full factorial of the ``plant:`` timing values, as `PlantTiming` fields."""
    keys = list(spec.timing)
    return [{TIMING_KEYS[k]: v for k, v in zip(keys, values)}
            for values in itertools.product(*(spec.timing[k] for k in keys))]


def count_runs(spec: StudySpec) -> int:
    """Return the number of runs of ``spec`` without building them."""
    points = (sum(int(np.prod([len(v) for v in g.values()])) for g in spec.grids)
              if spec.grids else 1)
    points *= spec.sample.n if spec.sample is not None else 1
    timed = len(timing_levels(spec)) * len(spec.seeds)
    per_point = sum(1 if plant == SYNCHRONOUS else timed for plant in spec.plants)
    return len(spec.configs) * points * per_point


def expand(spec: StudySpec, max_runs: int = MAX_RUNS) -> list[RunCase]:
    """Return every run of ``spec``, each configuration validated; refuse > ``max_runs``."""
    total = count_runs(spec)
    if total > max_runs:
        raise InvalidSpec(f'the study has {total} runs, more than --max-runs {max_runs}; '
                          'shrink the design or raise --max-runs')
    cases = list(_cases(spec))
    seen: dict[tuple, int] = {}
    for case in cases:
        key = tuple(sorted((k, repr(v)) for k, v in case.settings.items()))
        if key in seen:
            raise InvalidSpec(f'the design runs {_describe(case.settings)} twice '
                              f'(runs {seen[key]} and {case.run})')
        seen[key] = case.run
    return cases


def _cases(spec: StudySpec) -> Iterator[RunCase]:
    points = design_points(spec)
    levels = timing_levels(spec)
    run = 0
    for config_name in spec.configs:
        base = load_config(config_name and _config_file(config_name), spec.overrides)
        for point in points:
            config = _configure(base, point)
            bound = (spec.error_bound_mm if spec.error_bound_mm is not None
                     else config.delta * 1e3 * (1.0 + DELTA_TOLERANCE))
            columns = {'config': config_name, **point}
            for plant in spec.plants:
                if plant == SYNCHRONOUS:
                    timings: list[PlantTiming | None] = [None]
                else:
                    timings = [PlantTiming(**level, seed=seed)
                               for level in levels for seed in spec.seeds]
                for timing in timings:
                    yield RunCase(run, config, plant, timing, {
                        **columns, 'plant': plant, **_timing_columns(timing),
                        'error_bound_mm': bound})
                    run += 1


def _config_file(name: str):
    from .spec import resolve_config
    return resolve_config(name)


def _configure(base: ControllerConfig, point: Mapping[str, Any]) -> ControllerConfig:
    values = {k: (list(v) if isinstance(v, tuple) else v) for k, v in point.items()}
    try:
        config = base.with_values(**values)
        control_steps(config)
    except InvalidParameter as exc:
        where = f' at {_describe(point)}' if point else ''
        raise InvalidSpec(f'{exc}{where}') from None
    return config


def _timing_columns(timing: PlantTiming | None) -> dict[str, Any]:
    columns: dict[str, Any] = {name: None if timing is None else getattr(timing, name)
                               for name in TIMING_COLUMNS}
    columns['seed'] = None if timing is None else timing.seed
    return columns


def _describe(settings: Mapping[str, Any]) -> str:
    return ', '.join(f'{k}={v}' for k, v in settings.items() if v is not None)
