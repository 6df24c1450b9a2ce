"""
Design studies: a spec of parameter grids or samples, plants and seeds, run on Dask.

`spec` reads and checks a spec, `design` expands it into runs, `runner` executes one,
`engine` maps the runs in this process or on a Dask cluster, `store` keeps the rows
(Parquet, one part per finished run), `run` ties them together and `report` finds the
non-dominated (W_M, W_C) settings. ``baxter_ctrl study`` and ``study-report`` are the
command line; `pareto.sweep` and `robustness.run_matrix` are studies too.
"""

from .design import expand, RunCase
from .engine import DaskEngine, EngineError, SerialEngine
from .run import run_study, StudyResult
from .runner import run_case, RunResult, TIMING_FIELDS
from .spec import InvalidSpec, load_spec, MAX_RUNS, read_spec_file, StudySpec
from .store import load_results, ResultStore

__all__ = ['DaskEngine', 'EngineError', 'expand', 'InvalidSpec', 'load_results', 'load_spec',
           'MAX_RUNS', 'read_spec_file', 'ResultStore', 'run_case', 'run_study', 'RunCase',
           'RunResult', 'SerialEngine', 'StudyResult', 'StudySpec', 'TIMING_FIELDS']
