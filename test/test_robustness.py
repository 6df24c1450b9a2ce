"""The robustness matrix as a study: its rows, its table, its progress, its directory."""

from baxter_constrained_ctrl import cli
from baxter_constrained_ctrl.offline.closed_loop import PlantTiming
from baxter_constrained_ctrl.offline.robustness import (
    cases, format_latency_table, format_table, latency_cases, run_latency_axis, run_matrix)
from baxter_constrained_ctrl.offline.simulation import simulate
from baxter_constrained_ctrl.offline.study import load_results
from baxter_constrained_ctrl.params import load_config
from baxter_constrained_ctrl.resources import config_path


def short_config(tmp_path, name='short.yaml'):
    path = tmp_path / name
    path.write_text(config_path('controller').read_text().replace(
        'duration: 40.0', 'duration: 1.0'))
    return str(path)


def test_the_matrix_rows_are_the_cells_in_table_order(tmp_path):
    config = short_config(tmp_path)
    matrix = cases(['closed_form', 'qp'], [config], ['synchronous', 'kinematic'])
    seen = []
    rows = run_matrix(matrix, 1, PlantTiming(seed=3), lambda *a: seen.append(a[:2]))
    assert [(r['controller'], r['config'], r['plant']) for r in rows] == [
        (c.controller, c.config, c.plant) for c in matrix]
    assert seen == [(1, 4), (2, 4), (3, 4), (4, 4)]
    # a cell's row is its names and the report's summary, as `simulate` gives it
    assert rows[0] == {'controller': 'closed_form', 'config': config, 'plant': 'synchronous',
                       **{k: v for k, v in simulate(load_config(config), 'closed_form')
                          .summary().items() if k != 'step_time_ms'},
                       'step_time_ms': rows[0]['step_time_ms']}
    table = format_table(rows)
    assert table.count('\n') == 5 and f'| {config} | qp | kinematic |' in table


def test_robustness_keeps_its_runs_as_a_study_with_out(tmp_path, capsys):
    config = short_config(tmp_path)
    out = tmp_path / 'matrix'
    assert cli.main(['robustness', '--configs', config, '--controllers', 'closed_form',
                     '--plants', 'synchronous,dynamic', '--jobs', '2', '--out', str(out)]) == 0
    captured = capsys.readouterr()
    assert f'| {config} | closed_form | dynamic |' in captured.out
    assert '[2/2]' in captured.err
    rows = load_results(out)
    assert [(r['plant'], r['seed']) for r in rows] == [('synchronous', None), ('dynamic', 0)]
    assert rows[1]['latency_s'] == 0.002 and rows[1]['publish_rate_hz'] == 100.0


def test_a_latency_row_tracks_within_2_mm_without_chatter(tmp_path):
    # the QP at 500 Hz on the dynamic plant, joint states 3 periods + up to 2 ms late,
    # commands 1 period + up to 2 ms late: the prediction from the stamps keeps it on
    # the path, and it never switches to the fallback
    path = tmp_path / 'short.yaml'
    path.write_text(config_path('controller').read_text().replace(
        'duration: 40.0', 'duration: 3.0'))
    rows = latency_cases(configs=[str(path)], rates_hz=[500.0], plants=['dynamic'])
    assert [(r.rate_hz, r.command_delayed) for r in rows] == [(500.0, False), (500.0, True)]
    row = run_latency_axis(rows[1:])[0]
    assert (row['latency_ms'], row['jitter_ms']) == (6.0, 2.0)
    assert (row['command_latency_ms'], row['command_jitter_ms']) == (2.0, 2.0)
    assert row['max_abs_error_after_settle_mm'] <= 2.0
    assert row['fallbacks'] == 0 and row['fallback_switches'] == 0
    table = format_latency_table([row])
    assert '| 500 | dynamic | 6 + U(0, 2) | 2 + U(0, 2) |' in table


def test_the_latency_axis_sets_its_own_timing(capsys):
    assert cli.main(['robustness', '--axis', 'latency', '--latency', '0.01']) == 2
    assert ("--latency applies to the plants axis only (the latency axis sets its rows' "
            'timing and plants, and keeps no study directory)') in capsys.readouterr().err
