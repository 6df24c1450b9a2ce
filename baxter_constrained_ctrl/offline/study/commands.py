"""
``baxter_ctrl study SPEC --out DIR`` and ``baxter_ctrl study-report DIR``.

``study`` checks the spec and every run, runs them on Dask (a local cluster, or
``--scheduler``'s), shows the progress on stderr, writes the rows to ``DIR`` as they
finish and prints the report; ``study-report`` prints the report again from ``DIR``.
"""

from __future__ import annotations

import argparse
import sys

from .engine import DaskEngine
from .progress import Progress
from .report import analyse, design_parameters_of, format_report, plot_groups
from .run import run_study
from .spec import MAX_RUNS, read_spec_file
from .store import load_results, load_spec_as_run, RESULTS


def cmd_study(args: argparse.Namespace) -> int:
    """Run a study; exit 1 if a run failed (its row holds the error)."""
    spec = read_spec_file(args.spec)
    engine = DaskEngine(args.scheduler, args.workers)
    shown: dict[str, Progress] = {}

    def before_start(todo: int, done: int) -> None:
        where = args.scheduler or (f'a local cluster of {engine.workers} worker'
                                   + ('s' if engine.workers > 1 else ''))
        print(f'study: {todo + done} runs' + (f', {done} done before, {todo} to run'
                                              if done else '') + f' on {where}',
              file=sys.stderr, flush=True)
        shown['progress'] = Progress(todo + done, done)

    study = run_study(spec, args.out, engine, resume=args.resume, max_runs=args.max_runs,
                      progress=lambda result: shown['progress'](result),
                      before_start=before_start, on_ready=lambda: shown['progress'].start())
    print(f'{len(study.results)} runs ({len(study.failed)} failed) in '
          f'{study.wall_time_s:.1f} s on {study.workers} '
          + ('worker' if study.workers == 1 else 'workers')
          + (f', {study.resumed} done before' if study.resumed else '')
          + f'; rows: {study.directory / RESULTS}')
    if study.results:
        print(f'engine: started in {study.startup_s:.1f} s; a run took {study.mean_run_s:.3f} '
              f's, and its worker {study.outside_runs_s * 1e3:.1f} ms more outside it '
              f'({study.outside_runs_s / max(study.mean_run_s, 1e-12):.1%}: overhead, and '
              'waiting for the last runs)')
    print(_report(study.directory, None, args.plot))
    return 1 if any(row.get('error') for row in study.rows) else 0


def cmd_study_report(args: argparse.Namespace) -> int:
    """Print the report of a study directory (also of one that was stopped)."""
    spec = load_spec_as_run(args.dir)
    rows = load_results(args.dir)
    failed = sum(1 for row in rows if row.get('error'))
    print(f'{args.dir}: {len(rows)} rows ({failed} failed)')
    print(_report(args.dir, args.error_bound, args.plot, spec))
    return 0


def _report(directory, error_bound_mm, plot: bool, spec=None) -> str:
    spec = spec if spec is not None else load_spec_as_run(directory)
    varied = design_parameters_of(spec)
    groups = analyse(load_results(directory), varied, error_bound_mm)
    text = format_report(groups, varied)
    if plot:
        paths = plot_groups(groups, varied, directory)
        text += '\n\nfronts: ' + ', '.join(str(p) for p in paths)
    return text


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a whole number >= 1, got {text!r}') from None
    if value < 1:
        raise argparse.ArgumentTypeError(f'expected a whole number >= 1, got {text!r}')
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float('nan')
    if not value > 0 or value == float('inf'):
        raise argparse.ArgumentTypeError(f'expected a number > 0, got {text!r}')
    return value


def add_parsers(sub) -> None:
    """Add ``study`` and ``study-report`` to ``baxter_ctrl``'s sub-commands."""
    p = sub.add_parser('study', help='a design study (grid or sample x plants x seeds) on '
                       'Dask; one Parquet row per run')
    p.add_argument('spec', metavar='SPEC.yaml', help='the study spec (doc/studies.md)')
    p.add_argument('--out', required=True, metavar='DIR', help='the study directory: '
                   f'spec.yaml, {RESULTS}')
    p.add_argument('--scheduler', metavar='ADDRESS', help='a running Dask scheduler, e.g. '
                   'tcp://host:8786 (default: a local cluster)')
    p.add_argument('--workers', type=_positive_int, help='local cluster: worker processes '
                   '(default: cores; at most one per run)')
    p.add_argument('--resume', action='store_true', help='run only the runs DIR lacks')
    p.add_argument('--plot', action='store_true', help='draw each front as DIR/front-N.png')
    p.add_argument('--max-runs', type=_positive_int, default=MAX_RUNS,
                   help=f'refuse a larger study (default {MAX_RUNS})')
    p.set_defaults(handler=cmd_study)

    p = sub.add_parser('study-report', help="a study's fronts and best settings, again")
    p.add_argument('dir', metavar='DIR', help='a study directory')
    p.add_argument('--error-bound', type=_positive_float, metavar='MM',
                   help="bound on the settled max |e| [mm] (default: the rows')")
    p.add_argument('--plot', action='store_true', help='draw each front as DIR/front-N.png')
    p.set_defaults(handler=cmd_study_report)
