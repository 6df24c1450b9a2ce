"""
The alpha sweep: parsing, the non-dominated classification, a small front and its plot.

Arguments it cannot run are refused by `parse_alphas` and `sweep` and, in one line, by
``baxter_ctrl sweep``; its jobs are capped at the number of runs.
"""

from baxter_constrained_ctrl import cli
from baxter_constrained_ctrl.errors import InvalidParameter
from baxter_constrained_ctrl.offline import pareto
from baxter_constrained_ctrl.offline.pareto import (MAX_RUNS, non_dominated, parse_alphas,
                                                    plot_front, sweep)
from baxter_constrained_ctrl.params import load_config
from baxter_constrained_ctrl.resources import config_path
from helpers import cli_refuses, default_config
import numpy as np
import pytest


def test_parse_alphas_is_inclusive_and_checked():
    assert parse_alphas('0:1:0.25') == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert len(parse_alphas('0:1:0.01')) == 101
    for bad in ('0:1', '1:0:0.1', '0:2:0.5', '0:1:0', 'a:b:c'):
        with pytest.raises(InvalidParameter, match='--alphas'):
            parse_alphas(bad)


def test_non_dominated_classification():
    points = np.array([[1.0, 5.0], [2.0, 4.0], [1.5, 3.0], [2.0, 4.0], [0.5, 5.0], [3.0, 1.0]])
    # (1.5, 3) is dominated by (2, 4); (0.5, 5) by (1, 5); equal points do not dominate
    assert non_dominated(points).tolist() == [True, True, False, True, False, True]


def test_a_small_sweep_gives_a_front_and_a_plot(tmp_path):
    config = load_config(config_path('paper'), {'duration': 2.0})
    result = sweep(config, [0.0, 0.5, 1.0], jobs=2)
    assert [p['alpha'] for p in result['points']] == [0.0, 0.5, 1.0]
    assert result['non_dominated_count'] == sum(not p['dominated'] for p in result['points'])
    assert result['non_dominated_count'] >= 2         # alpha = 0 and 1 pull apart
    assert result['closed_form']['W_M'] > 0
    png = tmp_path / 'front.png'
    plot_front(result, png)
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and png.stat().st_size > 10_000


@pytest.mark.parametrize('text, message', [
    ('nan:1:0.1', "--alphas 'nan:1:0.1': START must be a finite number, got nan"),
    ('0:inf:0.1', "--alphas '0:inf:0.1': STOP must be a finite number, got inf"),
    ('0:1:inf', "--alphas '0:1:inf': STEP must be a finite number, got inf"),
    ('0:1:1e-9', f"--alphas '0:1:1e-9' gives 1000000000 runs; at most {MAX_RUNS}"),
])
def test_alphas_that_cannot_be_run_are_refused(capsys, text, message):
    with pytest.raises(InvalidParameter) as info:
        parse_alphas(text)
    assert message in str(info.value)
    cli_refuses(capsys, ['sweep', '--alphas', text], message)
    assert len(parse_alphas('0:1:0.0001')) == MAX_RUNS


@pytest.mark.parametrize('jobs', ['-1', '0'])
def test_jobs_below_one_are_refused(capsys, jobs):
    with pytest.raises(SystemExit) as info:
        cli.main(['sweep', '--jobs', jobs])
    assert info.value.code == 2
    assert f"argument --jobs: expected a whole number >= 1, got '{jobs}'" in \
        capsys.readouterr().err
    with pytest.raises(InvalidParameter, match='--jobs must be a whole number >= 1'):
        sweep(default_config(), [0.5], int(jobs))


def test_jobs_are_capped_at_the_number_of_runs(monkeypatch):
    started = []

    class Recording(pareto.DaskEngine):
        def __enter__(self):
            started.append(self.workers)
            return super().__enter__()
    monkeypatch.setattr(pareto, 'DaskEngine', Recording)
    result = sweep(default_config(duration=0.05), [0.0, 1.0], jobs=1000)
    # three runs: the QP at both alphas and the closed form
    assert started == [3] and len(result['points']) == 2
