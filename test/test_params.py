"""The parameter schema and YAML loading shared by the offline tools and the nodes."""

from baxter_constrained_ctrl.errors import InvalidParameter
from baxter_constrained_ctrl.params import (
    CONTROLLER_PARAMETERS, load_config, PAPER_THETA0, parse_overrides)
from baxter_constrained_ctrl.resources import config_path
import pytest


def test_controller_yaml_holds_every_parameter_at_its_default():
    config = load_config(config_path('controller'))
    for spec in CONTROLLER_PARAMETERS:
        assert config.values[spec.name] == pytest.approx(spec.default), spec.name


def test_paper_yaml_is_the_papers_settings():
    config = load_config(config_path('paper'))
    assert config.scaling == 'raw'
    assert config.dt_s == pytest.approx(0.01)
    assert config.qp_speed_limit == 1.0
    assert config.trajectory == 'figure8' and config.duration == 40.0
    assert config.initial_joint_positions == pytest.approx(list(PAPER_THETA0))


def write(tmp_path, text):
    path = tmp_path / 'p.yaml'
    path.write_text(text)
    return path


@pytest.mark.parametrize('body, message', [
    ('alpha: 1.5', r'alpha must be in \[0, 1\], got 1.5'),
    ('alpah: 0.5', "unknown parameter 'alpah'"),
    ('kp: 0.0', 'kp must be > 0'),
    ('kp: -1.0', r'kp must be in \[0, 1000\]'),
    ('rate_hz: 0.0', 'rate_hz must be > 0'),
    ('controller: pid', 'controller must be one of closed_form, qp, sqp'),
    ('alpha: fast', 'alpha must be a number'),
    ('alpha: .nan', 'alpha must be finite'),
    ('tool_offset: [0.0, 0.0]', 'tool_offset must have 3 entries, got 2'),
    ('qp_max_iter: 2.5', 'qp_max_iter must be an integer'),
    ('autostart: 1', 'autostart must be true or false'),
    # the closed form's stability bound at the rate: e(k+1) = (1 - kp T) e(k)
    ('kp: 250.0', r'kp T must be < 1 .* got kp 250 1/s at rate_hz 100: at most 100 1/s'),
    ('kp: 100.0', 'kp T must be < 1'),
])
def test_bad_values_in_yaml_are_refused_with_the_reason(tmp_path, body, message):
    path = write(tmp_path, f'controller_node:\n  ros__parameters:\n    {body}\n')
    with pytest.raises(InvalidParameter, match=message):
        load_config(path)


def test_kp_is_bounded_by_the_rate_and_the_closed_form_converges_below_it():
    assert load_config(None, {'kp': 250.0, 'rate_hz': 500.0}).kp == 250.0   # kp T = 0.5
    with pytest.raises(InvalidParameter, match='kp T must be < 1'):
        load_config(None, {'kp': 250.0})


def test_paper_yaml_keeps_the_papers_method():
    config = load_config(config_path('paper'))
    assert config.max_joint_acceleration == 0.0 and config.error_time_constant == 0.0
    assert config.constraint_anchor == 'body' and config.self_motion_speed == 0.0


def test_file_problems_name_the_file(tmp_path):
    with pytest.raises(InvalidParameter, match='cannot read parameter file'):
        load_config(tmp_path / 'missing.yaml')
    with pytest.raises(InvalidParameter, match='not valid YAML'):
        load_config(write(tmp_path, 'a: [1, 2'))
    with pytest.raises(InvalidParameter, match='must map to'):
        load_config(write(tmp_path, 'controller_node: 3\n'))


def test_overrides_parse_yaml_values_including_exponents():
    assert parse_overrides(['delta=1e-3', 'scaling=raw', 'alpha=0']) == {
        'delta': 0.001, 'scaling': 'raw', 'alpha': 0}
    with pytest.raises(InvalidParameter, match='key=value'):
        parse_overrides(['delta'])
    config = load_config(None, parse_overrides(['alpha=0', 'delta=2e-3']))
    assert config.alpha == 0.0 and config.delta == 0.002
    assert config.with_values(alpha=1.0).alpha == 1.0


def test_exponent_floats_in_files_read_as_numbers(tmp_path):
    config = load_config(write(tmp_path, 'controller_node:\n  ros__parameters:\n'
                                         '    qp_rho: 1e10\n    delta: 5e-4\n'))
    assert config.qp_rho == 1e10 and config.delta == 5e-4
