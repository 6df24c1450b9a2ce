"""A study's directory: one part per finished run, whole or absent; the table; resuming."""

import math

from baxter_constrained_ctrl.offline.study import (InvalidSpec, load_results, load_spec,
                                                   ResultStore, run_study, SerialEngine)
from baxter_constrained_ctrl.offline.study.store import PARTS, RESULTS
import pyarrow.parquet as pq
import pytest

SPEC = {'config': None, 'plants': ['synchronous'], 'seeds': [0]}


def row(run, **extra):
    return {'run': run, 'alpha': 0.1 * run, 'W_M': 1.0 + run, 'error': None, **extra}


def test_parts_are_whole_or_absent_and_gather_into_one_table(tmp_path):
    store = ResultStore(tmp_path / 'study')
    assert store.begin(SPEC, resume=False) == set()
    store.add(row(2))
    store.add(row(0))
    # what a SIGKILL during a write leaves: a temporary file, never a part
    (store.parts / '.run-000001.parquet.123.tmp').write_bytes(b'PAR1 half a file')
    assert [r['run'] for r in load_results(store.directory)] == [0, 2]
    assert store.finished_runs() == {0, 2}
    # a failed run's row lacks the report's columns: they are null in the table
    store.add({'run': 1, 'alpha': 0.1, 'error': 'ValueError: no', 'W_M': None})
    path = store.gather()
    assert path == store.directory / RESULTS and not (store.directory / PARTS).exists()
    table = pq.read_table(path)
    assert table.column('run').to_pylist() == [0, 1, 2]
    assert table.column('W_M').to_pylist() == [1.0, None, 3.0]
    assert table.column('error').to_pylist() == [None, 'ValueError: no', None]


def test_a_directory_is_resumed_only_with_the_same_spec(tmp_path):
    store = ResultStore(tmp_path / 'study')
    store.begin(SPEC, resume=False)
    store.add(row(0))
    with pytest.raises(InvalidSpec, match='holds a study already; --resume finishes it'):
        ResultStore(store.directory).begin(SPEC, resume=False)
    with pytest.raises(InvalidSpec, match=r'is another study \(it differs in seeds\)'):
        ResultStore(store.directory).begin({**SPEC, 'seeds': [1]}, resume=True)
    assert ResultStore(store.directory).begin(SPEC, resume=True) == {0}
    with pytest.raises(InvalidSpec, match='does not exist; nothing to resume'):
        ResultStore(tmp_path / 'new').begin(SPEC, resume=True)
    (tmp_path / 'other').mkdir()
    (tmp_path / 'other' / 'notes.txt').write_text('mine')
    with pytest.raises(InvalidSpec, match='is not empty and holds no study'):
        ResultStore(tmp_path / 'other').begin(SPEC, resume=False)


def test_a_run_that_raises_is_a_row_with_its_error(tmp_path):
    outside = [3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]       # s0 beyond its limit: the run raises
    spec = load_spec({'duration': 0.5, 'grid': {'initial_joint_positions': [outside]}})
    study = run_study(spec, tmp_path / 'study', SerialEngine())
    assert len(study.rows) == 1 and len(study.failed) == 1
    failed = study.rows[0]
    assert 'initial_joint_positions' in failed['error'] and failed['W_M'] is None
    assert math.isfinite(failed['wall_time_s'])


def test_a_waypoints_file_that_cannot_be_read_is_refused_before_any_run(tmp_path):
    spec = load_spec({'duration': 0.5, 'trajectory': 'waypoints',
                      'grid': {'waypoints_file': [str(tmp_path / 'missing.csv')]}})
    with pytest.raises(InvalidSpec, match='missing.csv'):
        run_study(spec, tmp_path / 'study', SerialEngine())
    assert not (tmp_path / 'study').exists() or not any((tmp_path / 'study').iterdir())


def test_a_resumed_study_runs_only_the_missing_runs(tmp_path):
    spec = load_spec({'duration': 0.5, 'grid': {'alpha': [0.0, 0.5, 1.0]}})
    first = run_study(spec, tmp_path / 'study', SerialEngine())
    kept = first.rows
    # as if the study had been killed after its first run: only that part is left
    store = ResultStore(tmp_path / 'study')
    (store.directory / RESULTS).unlink()
    store.add(kept[0])
    again = run_study(spec, tmp_path / 'study', SerialEngine(), resume=True)
    assert again.resumed == 1 and [r.run for r in again.results] == [1, 2]
    assert again.rows[0] == kept[0]                 # not run again: same wall time, worker
    assert [r['W_M'] for r in again.rows] == [r['W_M'] for r in kept]
