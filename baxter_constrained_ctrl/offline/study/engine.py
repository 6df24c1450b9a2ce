"""
Where a study's runs execute: in this process (`SerialEngine`) or on Dask (`DaskEngine`).

Both map `runner.run_case` over the cases and yield each `RunResult` as it finishes.
`DaskEngine` starts a `distributed.LocalCluster` (one single-threaded worker process per
core, on 127.0.0.1) or connects to a running scheduler (``tcp://host:8786``). Dask
reschedules the runs of a worker that dies; a run whose workers die
``distributed.scheduler.allowed-failures`` times (3) becomes a result with that error.
The workers must be able to import this package (doc/studies.md).
"""

from __future__ import annotations

import logging
import os
import signal
import threading
from typing import Any, Iterable, Iterator
import uuid

from .design import RunCase
from .runner import failed_result, run_case, RunResult
from ...errors import BaxterCtrlError


class EngineError(BaxterCtrlError):
    """The cluster cannot be started or reached, or its workers cannot run the package."""


class SerialEngine:
    """Every run in this process, one after the other (the reference for the others)."""

    workers: int = 1

    def __enter__(self) -> 'SerialEngine':
        return self

    def __exit__(self, *exc) -> None:
        return None

    def run(self, cases: Iterable[RunCase]) -> Iterator[RunResult]:
        """Yield the result of each case in turn."""
        for case in cases:
            yield run_case(case)


class DaskEngine:
    """A study on Dask: a `LocalCluster` of ``workers`` processes, or ``scheduler``'s."""

    scheduler: str | None
    workers: int | None
    """Local: the worker processes to start; a scheduler's: its workers once connected."""
    cluster: Any
    client: Any

    def __init__(self, scheduler: str | None = None, workers: int | None = None) -> None:
        if scheduler is not None and workers is not None:
            raise EngineError(f'--workers applies to the local cluster; the cluster at '
                              f'{scheduler} has the workers it was started with')
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                    or workers < 1):
            raise EngineError(f'--workers must be a whole number >= 1, got {workers!r}')
        self.scheduler = scheduler
        self.workers = (workers or os.cpu_count() or 1) if scheduler is None else None
        self.cluster = None
        self.client = None

    def __enter__(self) -> 'DaskEngine':
        import dask
        from distributed import Client, LocalCluster
        from .worker_setup import WorkerSetup
        try:
            if self.scheduler is None:
                # the workers are born ignoring SIGINT (an ignored signal stays ignored
                # across exec); the plugin does the same for a worker restarted later
                main = threading.current_thread() is threading.main_thread()
                previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
                try:
                    # Dask's sampling profiler walks the run's stack every 10 ms: not
                    # wanted here (the nannies hand this configuration to their workers)
                    with dask.config.set({'distributed.worker.profile.enabled': False}):
                        self.cluster = LocalCluster(
                            n_workers=self.workers, threads_per_worker=1, processes=True,
                            host='127.0.0.1', dashboard_address=None,
                            silence_logs=logging.ERROR)
                finally:
                    if main:
                        signal.signal(signal.SIGINT, previous)
                self.client = Client(self.cluster)
            else:
                self.client = Client(self.scheduler, timeout='10s')
        except (OSError, TimeoutError, RuntimeError) as exc:
            self.__exit__()
            where = self.scheduler or 'a local cluster'
            raise EngineError(f'cannot start or reach {where}: {exc}') from None
        try:
            plugin = WorkerSetup(self.scheduler is None)
            register = getattr(self.client, 'register_plugin', None)   # distributed >= 2023.9
            if register is None:
                self.client.register_worker_plugin(plugin)
            else:
                register(plugin)
        except Exception as exc:     # noqa: B902 - whatever the workers raised
            self.__exit__()
            raise EngineError(
                f'the workers cannot run baxter_constrained_ctrl ({type(exc).__name__}: '
                f'{exc}); install the package where they run (doc/studies.md)') from None
        if self.scheduler is not None:
            try:
                info = self.client.scheduler_info(n_workers=-1)   # all of them, not 5
            except TypeError:                                     # distributed < 2025
                info = self.client.scheduler_info()
            self.workers = len(info['workers'])
        return self

    def __exit__(self, *exc) -> None:
        for thing in (self.client, self.cluster):
            if thing is not None:
                try:
                    thing.close()
                except Exception:    # noqa: B902 - closing after a failure: say nothing
                    pass
        self.client = self.cluster = None

    def run(self, cases: Iterable[RunCase]) -> Iterator[RunResult]:
        """Submit every case; yield each result as its run finishes."""
        from distributed import as_completed
        cases = list(cases)
        if not cases:
            return
        study = uuid.uuid4().hex[:12]
        futures = self.client.map(run_case, cases, pure=False,
                                  key=[f'baxter-run-{study}-{c.run}' for c in cases])
        by_key = {f.key: case for f, case in zip(futures, cases)}
        completed = as_completed(futures, with_results=True, raise_errors=False)
        for future, result in completed:
            if isinstance(result, RunResult):
                yield result
            else:                 # the run never returned: its workers died too often
                yield failed_result(by_key[future.key],
                                    f'{type(result).__name__}: {result}')
            future.release()
