"""
``baxter_ctrl sweep``: one simulation per alpha, the (W_M, W_C) Pareto front (paper Fig. 7).

The sweep is a study (`study.run_study`): the QP at every alpha and the closed form once,
on the synchronous plant, on Dask workers (or in this process for ``jobs=1``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .simulation import control_steps
from .study import DaskEngine, load_spec, run_study, SerialEngine, StudySpec
from .study.run import raise_for_failures
from .study.spec import SCHEMA
from ..errors import InvalidParameter, shown
from ..interface import SYNCHRONOUS
from ..params import ControllerConfig

MAX_RUNS = 10_001
"""The most alphas one sweep runs (a STEP of 1e-4 over [0, 1])."""


def parse_alphas(text: str) -> list[float]:
    """Parse ``START:STOP:STEP`` (inclusive of STOP) into at most `MAX_RUNS` alphas in [0, 1]."""
    try:
        start, stop, step = (float(x) for x in text.split(':'))
    except ValueError:
        raise InvalidParameter(f'--alphas expects START:STOP:STEP, got {shown(text)}') from None
    for name, value in (('START', start), ('STOP', stop), ('STEP', step)):
        if not math.isfinite(value):
            raise InvalidParameter(f'--alphas {shown(text)}: {name} must be a finite number, '
                                   f'got {value}')
    if step <= 0 or start > stop or start < 0 or stop > 1:
        raise InvalidParameter(
            f'--alphas needs 0 <= START <= STOP <= 1 and STEP > 0, got {shown(text)}')
    count = int(np.floor((stop - start) / step + 1e-9)) + 1
    if count > MAX_RUNS:
        raise InvalidParameter(f'--alphas {shown(text)} gives {count} runs; at most {MAX_RUNS} '
                               f'(a STEP of at least {(stop - start) / (MAX_RUNS - 1):.3g})')
    return [round(start + i * step, 10) for i in range(count)]


def non_dominated(points: np.ndarray) -> np.ndarray:
    """
    Mask of the rows of ``points`` (k, 2) that no other row dominates (both maximised).

    Row j dominates row i if it is >= in both objectives and > in at least one.
    """
    points = np.asarray(points, dtype=float)
    ge = np.all(points[None, :, :] >= points[:, None, :], axis=2)   # [i, j]: j >= i
    gt = np.any(points[None, :, :] > points[:, None, :], axis=2)
    return ~np.any(ge & gt, axis=1)


def sweep_spec(config: ControllerConfig, alphas: list[float]) -> StudySpec:
    """
    Return the sweep as a study: the QP at every alpha, and the closed form once.

    The configuration enters as its values that differ from the defaults (so the spec
    as run is complete without the file it came from).
    """
    fixed = {name: value for name, value in config.as_dict().items()
             if value != SCHEMA[name].default and name not in ('alpha', 'controller')}
    return load_spec({**fixed, 'plants': [SYNCHRONOUS],
                      'grid': [{'controller': ['qp'], 'alpha': list(alphas)},
                               {'controller': ['closed_form']}]})


def sweep(config: ControllerConfig, alphas: list[float], jobs: int | None = None,
          out: str | Path | None = None) -> dict:
    """
    Run the QP for every alpha (on ``jobs`` Dask workers) and classify the pairs.

    ``jobs`` (default: the number of cores) must be >= 1 and is capped at the number of
    runs; 1 runs them in this process. ``out``: also keep the runs as a study directory
    (``results.parquet``, ``spec.yaml``). On Ctrl-C the workers are stopped and
    `KeyboardInterrupt` reaches the caller, with no worker tracebacks.
    """
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise InvalidParameter(f'--jobs must be a whole number >= 1, got {shown(jobs)}')
    if not alphas:
        raise InvalidParameter('the sweep needs at least one alpha')
    control_steps(config)                     # refuse a run shorter than a period up front
    spec = sweep_spec(config, alphas)
    engine = SerialEngine() if jobs == 1 else DaskEngine(workers=jobs)
    study = run_study(spec, out, engine, max_runs=MAX_RUNS + 1)
    raise_for_failures(study)
    qp = [r for r in study.rows if r['controller'] == 'qp']
    closed = next(r for r in study.rows if r['controller'] == 'closed_form')
    points = [{'alpha': r['alpha'], 'W_M': r['W_M'], 'W_C': r['W_C'],
               'fallbacks': r['fallbacks'], 'max_abs_error_mm': r['max_abs_error_mm']}
              for r in qp]
    front = non_dominated(np.array([[p['W_M'], p['W_C']] for p in points]))
    for point, keep in zip(points, front):
        point['dominated'] = not bool(keep)
    return {'points': points, 'non_dominated_count': int(front.sum()),
            'closed_form': {'W_M': closed['W_M'], 'W_C': closed['W_C']},
            'scaling': config.scaling, 'dt_s': config.dt_s}


def plot_front(result: dict, path: str | Path) -> None:
    """Draw the paper's Figure 7: dominated and non-dominated pairs, alpha labels on the front."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    points = result['points']
    fig, ax = plt.subplots(figsize=(7, 5))
    dom = [p for p in points if p['dominated']]
    front = sorted((p for p in points if not p['dominated']), key=lambda p: p['W_M'])
    ax.scatter([p['W_M'] for p in dom], [p['W_C'] for p in dom], marker='x', color='0.55',
               label=f'dominated ({len(dom)})')
    ax.plot([p['W_M'] for p in front], [p['W_C'] for p in front], 'o-', color='tab:red',
            label=f'non-dominated ({len(front)})')
    # label the front where labels do not pile up: at least 6 % of the axes apart
    span = np.ptp([[p['W_M'], p['W_C']] for p in points], axis=0) + 1e-12
    last = None
    for p in front:
        here = np.array([p['W_M'], p['W_C']]) / span
        if last is None or np.linalg.norm(here - last) > 0.06 or p is front[-1]:
            ax.annotate(f"α={p['alpha']:g}", (p['W_M'], p['W_C']),
                        textcoords='offset points', xytext=(4, 4), fontsize=7)
            last = here
    cf = result['closed_form']
    ax.scatter([cf['W_M']], [cf['W_C']], marker='*', s=160, color='tab:blue',
               label='closed-form scheme')
    ax.set_xlabel('W_M = Σ w_M T')
    ax.set_ylabel('W_C = Σ w_C T')
    ax.set_title(f"Pareto front of the QP over α ({result['scaling']} scaling)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
