"""
`run_study`: a spec expanded, checked, run on an engine, its rows written as they finish.

Everything is checked before the first run: the spec, every run's configuration, the
number of runs, the output directory (a directory holding another study is refused, a
resumed one must hold the same spec). Then each run goes to the engine and each result,
as it arrives, becomes a row in the store; a resumed study runs only the runs the
directory does not hold yet.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
import time
from typing import Any, Callable

from .design import expand, RunCase
from .engine import DaskEngine, SerialEngine
from .runner import RunResult
from .spec import MAX_RUNS, StudySpec
from .store import ResultStore
from ...errors import BaxterCtrlError

Engine = SerialEngine | DaskEngine


class RunFailed(BaxterCtrlError):
    """A run of a sweep or a matrix raised: the table it belongs to cannot be made."""


@dataclass
class StudyResult:
    """A study's runs and rows (design order), with how long it took on how many workers."""

    cases: list[RunCase]
    results: list[RunResult]
    """The runs this call ran, by ``run`` (a resumed study's earlier runs are not here)."""
    rows: list[dict[str, Any]]
    """Every row of the study, this call's and, when resumed, the earlier ones."""
    wall_time_s: float
    workers: int
    directory: Path | None = None
    resumed: int = 0
    startup_s: float = 0.0
    """Of ``wall_time_s``, the time the engine took to start (a cluster's workers)."""
    failed: list[RunResult] = field(default_factory=list)

    @property
    def outside_runs_s(self) -> float:
        """
        Return the worker time per run spent outside the runs [s].

        ``(workers (wall - startup) - sum of the runs' wall times) / runs``: the engine's
        overhead (scheduling, transfer, the rows written), plus, with several workers,
        the time some waited at the end for the last runs.
        """
        if not self.results:
            return 0.0
        busy = sum(r.wall_time_s for r in self.results if r.wall_time_s == r.wall_time_s)
        return ((self.wall_time_s - self.startup_s) * self.workers - busy) / len(self.results)

    @property
    def mean_run_s(self) -> float:
        """Return the mean wall time of this call's runs [s]."""
        times = [r.wall_time_s for r in self.results if r.wall_time_s == r.wall_time_s]
        return sum(times) / len(times) if times else 0.0


def run_study(spec: StudySpec, out: str | Path | None = None, engine: Engine | None = None,
              resume: bool = False, max_runs: int = MAX_RUNS,
              progress: Callable[[RunResult], None] | None = None,
              before_start: Callable[[int, int], None] | None = None,
              on_ready: Callable[[], None] | None = None) -> StudyResult:
    """
    Run every run of ``spec`` on ``engine`` (default: a `LocalCluster`, one worker per core).

    ``out``: the study's directory (rows written as they finish; None keeps them in
    memory only). ``before_start(todo, done)`` is called once everything is checked,
    before the engine starts, ``on_ready()`` once it has started. A local cluster gets at
    most one worker per run.
    """
    cases = expand(spec, max_runs)
    store = ResultStore(out) if out is not None else None
    finished = store.begin(spec.as_dict(), resume) if store is not None else set()
    todo = [case for case in cases if case.run not in finished]
    engine = engine if engine is not None else DaskEngine()
    if isinstance(engine, DaskEngine) and engine.scheduler is None:
        engine.workers = max(1, min(engine.workers, len(todo)))
    if before_start is not None:
        before_start(len(todo), len(finished))
    started = time.perf_counter()
    results: list[RunResult] = []
    ready = started
    if todo:
        try:
            engine.__enter__()
        except BaseException:
            if store is not None and not finished and not resume:
                store.abandon()          # nothing ran: the directory is as it was
            raise
        try:
            ready = time.perf_counter()
            if on_ready is not None:
                on_ready()
            for result in engine.run(todo):
                if store is not None:
                    store.add(result.row())
                results.append(result)
                if progress is not None:
                    progress(result)
        finally:
            engine.__exit__(None, None, None)
    wall = time.perf_counter() - started
    results.sort(key=lambda r: r.run)
    if store is not None:
        store.gather()
        from .store import load_results
        rows = load_results(store.directory)
    else:
        rows = [r.row() for r in results]
    return StudyResult(cases, results, rows, wall, engine.workers or 0,
                       directory=store.directory if store else None, resumed=len(finished),
                       startup_s=ready - started,
                       failed=[r for r in results if r.error is not None])


def raise_for_failures(study: StudyResult) -> None:
    """Raise `RunFailed` naming the first failed run and its error, if any run failed."""
    if study.failed:
        first = study.failed[0]
        settings = ', '.join(f'{k}={v}' for k, v in first.settings.items() if v is not None)
        where = f'; the rows are in {study.directory}' if study.directory else ''
        raise RunFailed(f'{len(study.failed)} of {len(study.cases)} runs failed, the first '
                        f'({settings}): {first.error}{where}')
