"""A study's spec and design: every value checked, refused with the reason before any run."""

from baxter_constrained_ctrl import cli
from baxter_constrained_ctrl.offline.study import engine, expand, InvalidSpec, load_spec
from baxter_constrained_ctrl.offline.study.design import count_runs, sample_design
from baxter_constrained_ctrl.offline.study.spec import read_spec_file, Sample
import pytest
import yaml


def must_not_run(*_, **__):
    raise AssertionError('a run started before the spec was checked')


@pytest.mark.parametrize('document, message', [
    ({'grid': {'alpah': [0.1]}},
     "grid: unknown parameter 'alpah'; known parameters: allow_overload, alpha,"),
    ({'alpah': 0.3}, "unknown key 'alpah': neither a study key (config, plants, plant, grid, "
     'sample, seeds, error_bound_mm) nor a parameter'),
    ({'grid': {'alpha': [0.5, 1.5]}}, 'grid alpha: alpha must be in [0, 1], got 1.5'),
    ({'grid': {'delta': [0.0]}}, 'grid delta: delta must be > 0, got 0.0'),
    ({'grid': {'alpha': []}}, 'grid alpha is empty: the study would run nothing'),
    ({'grid': {}}, 'grid must map parameter names to lists of values'),
    ({'grid': []}, 'grid is empty: the study would run nothing'),
    ({'grid': {'alpha': 0.5}}, 'grid alpha must be a list, got 0.5'),
    ({'grid': {'alpha': [0.1, 0.1]}}, 'grid alpha lists 0.1 twice'),
    ({'plants': []}, 'plants is empty: the study would run nothing'),
    ({'plants': ['mujoco']}, "plants: 'mujoco' is not one of synchronous, kinematic, dynamic"),
    ({'plant': {'rate': [100]}}, "plant: unknown timing 'rate'; known: publish_rate, latency"),
    ({'plant': {'latency': [-0.1]}}, 'plant latency: plant timing latency_s out of range'),
    ({'seeds': [-1]}, 'seeds must be whole numbers >= 0, got -1'),
    ({'sample': {'n': 4, 'ranges': {'alpha': [0, 2]}}},
     'sample ranges alpha: alpha must be in [0, 1], got 2.0'),
    ({'sample': {'n': 0, 'ranges': {'alpha': [0, 1]}}}, 'sample n must be a whole number >= 1'),
    ({'sample': {'n': 4, 'method': 'grid', 'ranges': {'alpha': [0, 1]}}},
     'sample method must be one of sobol, lhs, random'),
    ({'sample': {'n': 4, 'ranges': {'scaling': [0, 1]}}},
     'sample ranges: scaling is not a number; vary it in the grid'),
    ({'alpha': 0.3, 'grid': {'alpha': [0.1]}}, 'alpha is both fixed (top level) and varied'),
    ({'duration': -1.0}, 'duration: duration must be in [0, 1e+06], got -1.0'),
    ({'config': 'nope.yaml'}, "config 'nope.yaml': no such file"),
    ({'error_bound_mm': 0}, 'error_bound_mm must be a number > 0 [mm], got 0'),
])
def test_a_bad_spec_is_refused_with_the_reason(document, message):
    with pytest.raises(InvalidSpec) as info:
        expand(load_spec(document))
    assert message in str(info.value)


def test_a_bad_combination_is_refused_before_any_run():
    with pytest.raises(InvalidSpec, match=r'constraint_kp T must be < 1 .* at constraint_kp=150'):
        expand(load_spec({'grid': {'constraint_kp': [5.0, 150.0]}}))
    with pytest.raises(InvalidSpec, match='duration = 0.001 s is shorter than one control'):
        expand(load_spec({'duration': 0.001}))


def test_too_many_runs_are_refused():
    spec = load_spec({'grid': {'alpha': [i / 100 for i in range(101)],
                               'kp': [float(k) for k in range(1, 100)]}})
    assert count_runs(spec) == 9999
    assert len(expand(spec)) == 9999
    with pytest.raises(InvalidSpec, match='the study has 9999 runs, more than --max-runs 100'):
        expand(spec, max_runs=100)


def test_the_design_is_the_factorial_in_a_fixed_order():
    spec = load_spec({'plants': ['synchronous', 'dynamic'], 'seeds': [0, 1],
                      'plant': {'publish_rate': [100, 500]},
                      'grid': [{'controller': ['qp'], 'alpha': [0.0, 1.0]},
                               {'controller': ['closed_form']}]})
    cases = expand(spec)
    # 3 settings x (1 synchronous + 2 rates x 2 seeds)
    assert len(cases) == count_runs(spec) == 15
    assert [c.run for c in cases] == list(range(15))
    first, second = cases[0].settings, cases[1].settings
    assert (first['alpha'], first['plant'], first['seed'], first['publish_rate_hz']) == \
        (0.0, 'synchronous', None, None)
    assert (second['plant'], second['publish_rate_hz'], second['seed']) == ('dynamic', 100, 0)
    assert cases[1].timing.seed == 0 and cases[2].timing.seed == 1
    assert cases[2].config.alpha == 0.0 and cases[5].config.alpha == 1.0
    assert cases[-1].config.controller == 'closed_form' and 'alpha' not in cases[-1].settings
    assert cases[0].settings['error_bound_mm'] == pytest.approx(1.05)   # 1.05 delta


def test_the_sample_is_seeded_and_inside_its_ranges():
    sample = Sample(n=16, method='sobol', ranges={'alpha': (0.0, 1.0), 'qp_max_iter': (10, 50)})
    points = sample_design(sample)
    assert points == sample_design(sample)
    assert len({p['alpha'] for p in points}) == 16
    assert all(0 <= p['alpha'] <= 1 and 10 <= p['qp_max_iter'] <= 50 for p in points)
    assert all(isinstance(p['qp_max_iter'], int) for p in points)
    assert points != sample_design(Sample(16, 'sobol', sample.ranges, seed=1))
    assert len(sample_design(Sample(5, 'lhs', sample.ranges))) == 5


def test_a_spec_reads_back_equal_from_its_normalised_form(tmp_path):
    path = tmp_path / 'spec.yaml'
    path.write_text('config: config/controller.yaml\nduration: 2.0\nplants: [dynamic]\n'
                    'plant: {latency: [0.002, 0.004]}\ngrid: {alpha: [0, 0.5]}\n'
                    'sample: {n: 4, ranges: {kp: [1, 50]}}\n')
    spec = read_spec_file(path)
    assert spec.configs == ('controller.yaml',)          # the package's own file, by name
    assert spec.overrides == {'duration': 2.0}
    assert spec.design_parameters == ('alpha', 'kp')
    normal = tmp_path / 'normal.yaml'
    normal.write_text(yaml.safe_dump(spec.as_dict()))
    assert read_spec_file(normal) == spec


def test_the_cli_refuses_a_bad_spec_before_any_run(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(engine.DaskEngine, '__enter__', must_not_run)
    spec = tmp_path / 'spec.yaml'
    cases = {'grid: {alpha: [0.5, 2.0]}\n': 'grid alpha: alpha must be in [0, 1], got 2.0',
             'grid: {nope: [1]}\n': "grid: unknown parameter 'nope'",
             'grid: {alpha: []}\n': 'grid alpha is empty',
             'grid: {alpha: [0.0, 0.5, 1.0]}\n': 'the study has 3 runs, more than --max-runs 2'}
    for text, message in cases.items():
        spec.write_text(text)
        assert cli.main(['study', str(spec), '--out', str(tmp_path / 'out'),
                         '--max-runs', '2']) == 2
        err = capsys.readouterr().err
        assert f'baxter_ctrl: error: {spec}: {message}' in err or message in err, err
        assert 'Traceback' not in err
        assert not (tmp_path / 'out').exists()
