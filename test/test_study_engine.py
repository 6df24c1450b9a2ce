"""
Studies on Dask: a local cluster and a running scheduler give the serial run's rows.

A real ``dask scheduler`` and ``dask worker`` processes run on 127.0.0.1 (free ports, a
scheduler file), each in its own process group, and are always stopped. A worker killed
mid-study loses no row; a study killed mid-way finishes with ``--resume``.
"""

import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from baxter_constrained_ctrl.offline.study import (DaskEngine, load_results, load_spec,
                                                   run_study, SerialEngine, TIMING_FIELDS)
from baxter_constrained_ctrl.offline.study.store import PARTS
import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
DASK = str(Path(sys.executable).parent / 'dask')
ENV = {**os.environ, 'PYTHONPATH': os.pathsep.join(
    p for p in (str(ROOT), os.environ.get('PYTHONPATH')) if p)}
SMALL = {'duration': 1.0, 'plants': ['synchronous', 'kinematic', 'dynamic'],
         'plant': {'publish_rate': [250], 'jitter': [0.001]}, 'seeds': [0, 1],
         'grid': [{'controller': ['qp'], 'alpha': [0.0, 1.0]}, {'controller': ['closed_form']}]}


def measured(column: str) -> bool:
    return column in TIMING_FIELDS or column.startswith('step_time_')


def same_numbers(rows, reference):
    """Every column of every row equal, but those that time the run or name its worker."""
    assert len(rows) == len(reference)
    for got, want in zip(rows, reference):
        assert {k: v for k, v in got.items() if not measured(k)} == \
            {k: v for k, v in want.items() if not measured(k)}


def wait_for(condition, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f'timed out after {timeout} s waiting for {what}')


def start(args, **kwargs):
    return subprocess.Popen(args, env=ENV, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, **kwargs)


def stop(process):
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGKILL)
    process.wait(timeout=30)


def start_worker(scheduler_file, name):
    return start([DASK, 'worker', '--scheduler-file', str(scheduler_file), '--nthreads', '1',
                  '--nworkers', '1', '--host', '127.0.0.1', '--no-dashboard', '--name', name,
                  '--death-timeout', '60'])


@pytest.fixture(scope='module')
def cluster(tmp_path_factory):
    """Yield (address, scheduler file) of a scheduler with two workers on 127.0.0.1."""
    from distributed import Client
    scheduler_file = tmp_path_factory.mktemp('dask') / 'scheduler.json'
    processes = [start([DASK, 'scheduler', '--host', '127.0.0.1', '--port', '0',
                        '--no-dashboard', '--scheduler-file', str(scheduler_file)])]
    try:
        wait_for(scheduler_file.exists, 60, 'the scheduler file')
        processes += [start_worker(scheduler_file, f'w{i}') for i in (1, 2)]
        with Client(scheduler_file=str(scheduler_file), timeout='30s') as client:
            client.wait_for_workers(2, timeout=60)
            yield client.scheduler.address, scheduler_file
    finally:
        for process in reversed(processes):
            stop(process)


def study_command(spec_file, out, *options):
    return [sys.executable, '-m', 'baxter_constrained_ctrl', 'study', str(spec_file),
            '--out', str(out), *options]


def test_a_local_cluster_gives_the_serial_rows():
    spec = load_spec(SMALL)
    serial = run_study(spec, engine=SerialEngine())
    parallel = run_study(spec, engine=DaskEngine(workers=2))
    assert len(serial.rows) == 3 * (1 + 2 * 2) and parallel.workers == 2
    same_numbers(parallel.rows, serial.rows)
    assert {r['worker'] for r in parallel.rows} != {r['worker'] for r in serial.rows}
    assert len({r['worker'] for r in parallel.rows}) == 2
    assert not parallel.failed


def test_a_study_through_a_running_scheduler_gives_the_serial_rows(cluster, tmp_path):
    address, _ = cluster
    spec_file = tmp_path / 'spec.yaml'
    spec_file.write_text(yaml.safe_dump(SMALL, sort_keys=False))
    out = tmp_path / 'study'
    done = subprocess.run(study_command(spec_file, out, '--scheduler', address), env=ENV,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert '15 runs (0 failed)' in done.stdout and 'on 2 workers' in done.stdout
    assert f'study: 15 runs on {address}' in done.stderr
    assert '15/15 done, 0 failed' in done.stderr
    rows = load_results(out)
    same_numbers(rows, run_study(load_spec(SMALL), engine=SerialEngine()).rows)
    assert {r['worker'].rsplit(':', 1)[0] for r in rows} == {'tcp://127.0.0.1'}
    assert yaml.safe_load((out / 'spec.yaml').read_text())['grid'] == SMALL['grid']


def test_a_worker_killed_mid_study_loses_no_row(cluster, tmp_path):
    from distributed import Client
    address, scheduler_file = cluster
    spec = {'duration': 4.0, 'plants': ['dynamic'], 'grid': {'alpha': [0.0, 0.25, 0.5, 0.75]},
            'seeds': [0, 1, 2]}
    spec_file = tmp_path / 'spec.yaml'
    spec_file.write_text(yaml.safe_dump(spec, sort_keys=False))
    out = tmp_path / 'study'
    victim = start_worker(scheduler_file, 'victim')
    study = None
    try:
        with Client(address, timeout='30s') as client:
            client.wait_for_workers(3, timeout=60)
            victim_address = next(a for a, w in client.scheduler_info(n_workers=-1)['workers']
                                  .items() if w['name'] == 'victim')
            study = subprocess.Popen(study_command(spec_file, out, '--scheduler', address),
                                     env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True)
            # kill the worker while it runs one of the study's runs
            wait_for(lambda: client.processing(workers=[victim_address])[victim_address],
                     120, 'a run on the victim')
            stop(victim)
        stdout, stderr = study.communicate(timeout=300)
    finally:
        stop(victim)
        if study is not None and study.poll() is None:
            study.kill()
    assert study.returncode == 0, stderr
    rows = load_results(out)
    assert [r['run'] for r in rows] == list(range(12))
    assert all(r['error'] is None for r in rows)
    assert '12 runs (0 failed)' in stdout


def test_a_killed_study_resumes_the_missing_runs_only(cluster, tmp_path):
    address, _ = cluster
    spec = {'duration': 2.0, 'plants': ['dynamic'], 'seeds': [0, 1, 2, 3, 4, 5],
            'grid': {'alpha': [0.0, 1.0]}}
    spec_file = tmp_path / 'spec.yaml'
    spec_file.write_text(yaml.safe_dump(spec, sort_keys=False))
    out = tmp_path / 'study'
    study = start(study_command(spec_file, out, '--scheduler', address))
    try:
        wait_for(lambda: len(list((out / PARTS).glob('run-*.parquet'))) >= 2
                 if (out / PARTS).is_dir() else False, 120, 'two finished runs')
    finally:
        stop(study)                       # SIGKILL: no clean-up of any kind
    kept = load_results(out)
    assert 2 <= len(kept) < 12
    done = subprocess.run(study_command(spec_file, out, '--scheduler', address, '--resume'),
                          env=ENV, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f'{len(kept)} done before, {12 - len(kept)} to run' in done.stderr
    rows = load_results(out)
    assert [r['run'] for r in rows] == list(range(12))
    by_run = {r['run']: r for r in rows}
    assert all(by_run[r['run']] == r for r in kept)     # the kept rows were not run again
    assert not (out / PARTS).exists()


def test_workers_are_for_the_local_cluster_only():
    from baxter_constrained_ctrl.offline.study import EngineError
    with pytest.raises(EngineError, match='--workers applies to the local cluster; the '
                       'cluster at tcp://127.0.0.1:8786 has the workers it was started with'):
        DaskEngine('tcp://127.0.0.1:8786', 2)
    with pytest.raises(EngineError, match='--workers must be a whole number >= 1, got 0'):
        DaskEngine(workers=0)
