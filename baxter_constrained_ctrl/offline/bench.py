"""
``baxter_ctrl bench``: time the evaluation and one control step of each controller.

All timings are taken in one process, so the ratios between them hold even on a shared,
noisy machine; the absolute numbers are for this machine only.
"""

from __future__ import annotations

import time

import numpy as np

from .simulation import simulate
from ..model.constrained_jacobian import ConstrainedArm
from ..params import ControllerConfig
from ..stats import distribution


def _stats_ms(seconds: np.ndarray) -> dict:
    """Return `stats.distribution` of ``seconds`` in ms, with the sample count."""
    return {**distribution(seconds, 1e3), 'samples': int(np.size(seconds))}


def bench_evaluation(system: ConstrainedArm, q0: np.ndarray, samples: int = 2000) -> dict:
    """
    Median / p99 of one full evaluation (gradients included) against the naive baseline.

    The baseline computes the same three gradients by central differences of the indices
    (14 extra evaluations), in the same process and at the same configurations.
    """
    rng = np.random.default_rng(0)
    configurations = q0 + rng.uniform(-0.05, 0.05, size=(samples, q0.size))
    full = np.empty(samples)
    for i, q in enumerate(configurations):
        started = time.perf_counter()
        system.evaluate(q)
        full[i] = time.perf_counter() - started
    baseline = np.empty(samples // 10)
    for i, q in enumerate(configurations[:baseline.size]):
        started = time.perf_counter()
        system.evaluate(q)
        for j in range(q.size):
            step = np.zeros(q.size)
            step[j] = 1e-6
            system.evaluate(q + step)
            system.evaluate(q - step)
        baseline[i] = time.perf_counter() - started
    result = {'evaluation': _stats_ms(full), 'evaluation_fd_baseline': _stats_ms(baseline)}
    result['fd_baseline_over_evaluation'] = (result['evaluation_fd_baseline']['median']
                                             / result['evaluation']['median'])
    return result


def bench_controllers(config: ControllerConfig, sqp_duration_s: float = 2.0) -> dict:
    """
    Step times (evaluation + command) over the paper trajectory for each controller.

    The SLSQP reference runs on the first ``sqp_duration_s`` seconds only (it is ~100x
    slower); the closed-form scheme and the QP run the whole trajectory.
    """
    result = {}
    for name in ('closed_form', 'qp'):
        report = simulate(config, name, keep_records=True)
        result[name] = _stats_ms(np.array([r.step_time_s for r in report.records]))
    report = simulate(config.with_values(duration=sqp_duration_s), 'sqp', keep_records=True)
    result['sqp'] = _stats_ms(np.array([r.step_time_s for r in report.records]))
    result['ratio_sqp_over_qp'] = result['sqp']['median'] / result['qp']['median']
    result['ratio_qp_over_closed_form'] = (result['qp']['median']
                                           / result['closed_form']['median'])
    return result


def format_bench(result: dict) -> str:
    """Readable lines of a bench result."""
    lines = []
    for key in ('evaluation', 'evaluation_fd_baseline', 'closed_form', 'qp', 'sqp'):
        if key in result:
            r = result[key]
            lines.append(f'{key:24s} median {r["median"]:8.3f} ms   p99 {r["p99"]:8.3f} ms'
                         f'   ({r["samples"]} samples)')
    for key in ('fd_baseline_over_evaluation', 'ratio_sqp_over_qp', 'ratio_qp_over_closed_form'):
        if key in result:
            lines.append(f'{key:28s} {result[key]:.1f}x')
    return '\n'.join(lines)
