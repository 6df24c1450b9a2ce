"""A study's analysis: groups by fixed setting, seeds taken together, the bounded front."""

from baxter_constrained_ctrl import cli
from baxter_constrained_ctrl.offline.study import load_spec, run_study, SerialEngine
from baxter_constrained_ctrl.offline.study.report import (analyse, design_parameters_of,
                                                          format_report, plot_groups)


def row(plant, alpha, w_m, w_c, error, seed=0, bound=1.05, failed=False, rate=100.0):
    return {'config': None, 'plant': plant, 'alpha': alpha, 'seed': seed,
            'publish_rate_hz': rate if plant != 'synchronous' else None,
            'W_M': None if failed else w_m, 'W_C': None if failed else w_c,
            'max_abs_error_after_settle_mm': None if failed else error, 'fallbacks': 0,
            'error_bound_mm': bound, 'error': 'boom' if failed else None}


ROWS = [
    row('dynamic', 0.0, 1.0, 9.0, 0.9), row('dynamic', 0.0, 1.2, 9.2, 1.0, seed=1),
    row('dynamic', 0.5, 2.0, 5.0, 0.5), row('dynamic', 0.5, 2.0, 5.0, 1.2, seed=1),
    row('dynamic', 1.0, 3.0, 4.0, 0.5), row('dynamic', 1.0, 3.0, 4.0, 0.5, seed=1),
    row('dynamic', 0.25, 0.5, 3.0, 0.1), row('dynamic', 0.25, 0.5, 3.0, 0.1, seed=1),
    row('dynamic', 0.75, 9.0, 9.0, 0.1, failed=True), row('dynamic', 0.75, 9.0, 9.0, 0.1, 1),
    row('synchronous', 0.0, 1.0, 2.0, 1.0), row('synchronous', 1.0, 2.0, 1.0, 1.0),
]


def test_the_front_holds_the_bound_in_every_seed():
    groups = analyse(ROWS, ['alpha'])
    assert [g.fixed['plant'] for g in groups] == ['dynamic', 'synchronous']
    dynamic = groups[0]
    by_alpha = {s.values['alpha']: s for s in dynamic.settings}
    assert by_alpha[0.0].W_M == 1.1 and by_alpha[0.0].W_C == 9.1      # means over seeds
    assert by_alpha[0.0].max_error_mm == 1.0 and by_alpha[0.0].holds  # worst seed
    assert not by_alpha[0.5].holds            # one seed outside the bound
    assert not by_alpha[0.75].holds and by_alpha[0.75].failed == 1
    # (0.5, 3) is dominated by (3, 4); the front is by decreasing W_M
    assert [s.values['alpha'] for s in dynamic.front] == [1.0, 0.0]
    assert [s.values['alpha'] for s in analyse(ROWS, ['alpha'], 1.5)[0].front] == \
        [1.0, 0.5, 0.0]                       # a looser bound lets alpha = 0.5 in


def test_the_report_names_the_groups_and_tables_the_front(tmp_path):
    groups = analyse(ROWS, ['alpha'])
    text = format_report(groups, ['alpha'])
    assert 'dynamic: 5 settings, 3 hold the error bound, 2 non-dominated, 1 runs failed' \
        in text
    assert '| 1 | 3.0000 | 4.00 | 0.500 | 1.050 | 2 | 0 |' in text
    assert 'synchronous: 2 settings, 2 hold the error bound, 2 non-dominated' in text
    paths = plot_groups(groups, ['alpha'], tmp_path)
    assert [p.name for p in paths] == ['front-1.png', 'front-2.png']
    assert all(p.read_bytes()[:4] == b'\x89PNG' for p in paths)


def test_design_parameters_come_from_the_spec_as_run():
    spec = {'grid': [{'controller': ['qp'], 'alpha': [0]}, {'delta': [0.001]}],
            'sample': {'n': 2, 'ranges': {'kp': [1, 2]}}}
    assert design_parameters_of(spec) == ['controller', 'alpha', 'delta', 'kp']


def test_study_report_prints_the_report_of_a_directory(tmp_path, capsys):
    spec = load_spec({'duration': 1.0, 'grid': {'alpha': [0.0, 1.0]}})
    run_study(spec, tmp_path / 'study', SerialEngine())
    assert cli.main(['study-report', str(tmp_path / 'study'), '--plot']) == 0
    out = capsys.readouterr().out
    assert f'{tmp_path / "study"}: 2 rows (0 failed)' in out
    assert 'synchronous: 2 settings, 2 hold the error bound' in out
    assert (tmp_path / 'study' / 'front-1.png').is_file()
