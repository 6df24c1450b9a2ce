"""
The Dask worker plugin of a study: the package imported and its kernels loaded once.

Registered by `engine.DaskEngine` on every worker, restarted ones included, so that the
first run of a worker is not charged Numba's cache load or MuJoCo's import.
"""

from __future__ import annotations

import signal

from distributed.diagnostics.plugin import WorkerPlugin


class WorkerSetup(WorkerPlugin):
    """
    Import the package and run each compiled kernel once, as `factory.warm_up` does.

    With ``ignore_interrupt`` (this machine's own workers) the worker also ignores SIGINT,
    so that a Ctrl-C, which reaches the whole process group, stops the study from its own
    process; a worker of a cluster started by hand keeps its Ctrl-C.
    """

    name: str = 'baxter-constrained-ctrl-study'
    idempotent: bool = True
    ignore_interrupt: bool

    def __init__(self, ignore_interrupt: bool = False) -> None:
        self.ignore_interrupt = ignore_interrupt

    def setup(self, worker) -> None:
        """Run on each worker as it joins."""
        if self.ignore_interrupt:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        from ...factory import build_constrained_arm, warm_up
        from ...params import load_config
        from ...runtime import dynamic_arm  # noqa: F401 - MuJoCo loaded before the first run
        config = load_config()
        warm_up(config, build_constrained_arm(config))
