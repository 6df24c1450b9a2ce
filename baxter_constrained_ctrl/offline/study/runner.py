"""
One run of a study, as a worker executes it: a `RunCase` in, a `RunResult` out.

`run_case` is the task every engine maps over the cases. It depends on the case alone
(the plants draw from the case's seed), so a run gives the same numbers on any worker;
only ``wall_time_s``, ``cpu_time_s``, ``worker`` and the step times are measurements of
where and when it ran. A run that raises gives a result with its ``error`` and no
report: it is recorded, not lost.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
import os
import socket
import time
import traceback
from typing import Any, Mapping

from .design import RunCase
from ..closed_loop import simulate_plant
from ..simulation import simulate
from ...interface import SYNCHRONOUS
from ...report import RunReport, step_time_summary

TIMING_FIELDS = ('wall_time_s', 'cpu_time_s', 'worker')
"""Columns that say where and how long a run ran: they differ between workers."""


@dataclass(frozen=True)
class RunResult:
    """What one run gives: the report's summary (None if it raised) or its error."""

    run: int
    settings: Mapping[str, Any]
    summary: Mapping[str, Any] | None
    error: str | None
    wall_time_s: float
    cpu_time_s: float
    worker: str

    def row(self) -> dict[str, Any]:
        """
        Return the table row: ``run``, the settings, every report field, the timing.

        The report's ``step_time_ms`` becomes ``step_time_{median,p99,max}_ms``; a report
        field that is also a setting (``alpha``, ``controller``) appears once.
        """
        row: dict[str, Any] = {'run': self.run, **self.settings}
        for key, value in (self.summary or empty_summary()).items():
            if isinstance(value, Mapping):
                row.update({f'{key.removesuffix("_ms")}_{k}_ms'
                            if key.endswith('_ms') else f'{key}_{k}': v
                            for k, v in value.items()})
            elif key not in row:
                row[key] = value
        row.update(error=self.error, wall_time_s=self.wall_time_s,
                   cpu_time_s=self.cpu_time_s, worker=self.worker)
        return row


def empty_summary() -> dict[str, Any]:
    """Return a report summary with every field None: the row of a run that failed."""
    out: dict[str, Any] = {f.name: None for f in fields(RunReport) if f.name != 'records'}
    out['step_time_ms'] = dict.fromkeys(step_time_summary([0.0]))
    return out


def run_case(case: RunCase) -> RunResult:
    """Run ``case`` (`simulate` or `simulate_plant`); never raise for the run's own errors."""
    started, cpu = time.perf_counter(), time.thread_time()
    summary, error = None, None
    try:
        if case.plant == SYNCHRONOUS:
            report = simulate(case.config)
        else:
            report = simulate_plant(case.config, plant=case.plant, timing=case.timing)
        summary = report.summary()
    except Exception as exc:     # noqa: B902 - any failure of one run is that run's result
        frame = traceback.extract_tb(exc.__traceback__)[-1]
        error = (f'{type(exc).__name__}: {exc} '
                 f'({os.path.basename(frame.filename)}:{frame.lineno})')
    return RunResult(case.run, case.settings, summary, error,
                     time.perf_counter() - started, time.thread_time() - cpu, worker_name())


def failed_result(case: RunCase, error: str) -> RunResult:
    """Return the result of a run that never finished (its worker died too often)."""
    return RunResult(case.run, case.settings, None, error, float('nan'), float('nan'), '')


def worker_name() -> str:
    """Return the Dask worker's address, or ``host:pid`` outside a worker."""
    try:
        from distributed import get_worker
        return get_worker().address
    except (ImportError, ValueError):
        return f'{socket.gethostname()}:{os.getpid()}'
