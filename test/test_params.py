"""The parameter schema and YAML loading shared by the offline tools and the nodes."""

from pathlib import Path

from baxter_constrained_ctrl.errors import BaxterCtrlError, InvalidParameter, shown
from baxter_constrained_ctrl.factory import build_constrained_arm
from baxter_constrained_ctrl.params import (
    CONTROLLER_PARAMETERS, load_config, PAPER_THETA0, parse_overrides, read_node_parameters,
    read_parameter_file)
from baxter_constrained_ctrl.resources import config_path
import pytest

PACKAGE = Path(__file__).resolve().parent.parent / 'baxter_constrained_ctrl'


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
    assert config.rest_speed == 0.0 and config.qp_fallback_hold == 0.0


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


# --- the YAML rules: one set, for the nodes and the tools ----------------------------------

def alias_bomb(levels=9):
    """Return a parameter file of some hundred bytes whose aliases expand to 9^levels values."""
    text = 'a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n'
    for i in range(1, levels):
        text += f'a{i}: &a{i} [' + ', '.join([f'*a{i - 1}' if i > 1 else '*a'] * 9) + ']\n'
    return text + f'controller_node:\n  ros__parameters:\n    controller: *a{levels - 1}\n'


@pytest.mark.parametrize('text, message', [
    (alias_bomb(), 'p.yaml: line 2, column 10: an alias (*a) is not accepted: write the value '
     'out'),
    ('controller_node:\n  ros__parameters:\n    <<: {alpha: 0.5}\n',
     'p.yaml: line 3, column 5: a merge key (<<) is not accepted: write the entries out'),
    ('controller_node:\n  ros__parameters:\n    alpha: 0.5\n    kp: 2.0\n    alpha: 0.7\n',
     "p.yaml: line 5, column 5: the key 'alpha' is given twice (first on line 3)"),
    ('controller_node:\n  ros__parameters:\n    alpha: 0.5\n---\nmock_baxter: {}\n',
     'p.yaml: line 4, column 1: a second document (---) is not accepted: a file holds one'),
    ('controller_node:\n  ros__parameters:\n    qp_max_iter: ' + '9' * 5000 + '\n',
     'p.yaml: a value YAML cannot convert: Exceeds the limit (4300 digits)'),
], ids=['alias', 'merge key', 'duplicate key', 'two documents', 'a 5000-digit integer'])
def test_yaml_that_stands_for_more_than_it_shows_is_refused(tmp_path, text, message):
    with pytest.raises(InvalidParameter) as refused:
        load_config(write(tmp_path, text))
    assert message in str(refused.value)
    assert len(str(refused.value)) < 600


def test_an_alias_bomb_is_refused_at_once_by_every_reader(tmp_path):
    # 500 bytes that expand to 9^9 strings: refused at the first alias, never expanded
    path = write(tmp_path, alias_bomb())
    assert path.stat().st_size < 600
    for read in (load_config, read_parameter_file, lambda p: read_node_parameters(p)):
        with pytest.raises(InvalidParameter, match=r'an alias \(\*a\) is not accepted'):
            read(path)
    with pytest.raises(InvalidParameter, match=r'--set .*an alias \(\*x\) is not accepted'):
        parse_overrides(['joints=[&x a, *x]'])


def test_a_parameter_file_that_is_not_utf8_is_refused_with_where(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_bytes(b'controller_node:\n  ros__parameters:\n    alpha: 0.5  # caf\xe9\n')
    with pytest.raises(InvalidParameter) as refused:
        load_config(path)
    assert str(refused.value) == (f'parameter file {path} is not UTF-8: byte 0xe9 at line 3, '
                                  'column 22 (byte 57); save it as UTF-8')


def test_a_byte_order_mark_is_read_past(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_bytes(b'\xef\xbb\xbfcontroller_node:\n  ros__parameters:\n    alpha: 0.25\n')
    assert load_config(path).alpha == 0.25


def test_a_parameter_file_is_at_most_a_mebibyte(tmp_path):
    path = write(tmp_path, 'controller_node:\n  ros__parameters:\n    alpha: 0.5\n'
                 + '#' * (1 << 20) + '\n')
    with pytest.raises(InvalidParameter, match=r'p.yaml is larger than 1 MiB; a parameter '
                       'file is at most 1 MiB'):
        load_config(path)


@pytest.mark.parametrize('body, message', [
    ('controller: ' + 'x' * 100_000, "controller must be one of closed_form, qp, sqp, got 'xxx"),
    ('tool_link: ' + 'x' * 100_000, "unknown link 'xxx"),
    ('constraint_normals: [' + ', '.join(['1'] * 30_000) + ']',
     'constraint_normals: [1, 1, 1, 1, 1, 1, 1, 1, ...] (30000 entries) holds integers'),
    ('x' * 1000 + ': 1.0', "unknown parameter 'xxx"),      # YAML's longest plain key
], ids=['a string', 'a link name', 'a list', 'a parameter name'])
def test_a_message_never_echoes_a_huge_value_whole(tmp_path, body, message):
    path = write(tmp_path, f'controller_node:\n  ros__parameters:\n    {body}\n')
    with pytest.raises(BaxterCtrlError) as refused:
        build_constrained_arm(load_config(path))
    assert message in str(refused.value)
    assert len(str(refused.value)) < 1500


def test_shown_cuts_a_value_and_says_how_large_it_was():
    assert shown('x' * 1000) == "'" + 'x' * 37 + '...' + 'x' * 38 + "' (1000 characters)"
    assert shown(list(range(100))) == '[0, 1, 2, 3, 4, 5, 6, 7, ...] (100 entries)'
    assert shown(0.5) == '0.5' and shown('qp') == "'qp'"


def test_yaml_is_read_only_through_the_packages_rules():
    # one set of rules: nothing else in the package hands text to a YAML parser
    offenders = []
    for path in PACKAGE.rglob('*.py'):
        text = path.read_text()
        for call in ('yaml.load(', 'yaml.safe_load(', 'yaml.full_load(', 'yaml.unsafe_load(',
                     'yaml.load_all(', 'yaml.safe_load_all(', 'YAML('):
            if call in text and path != PACKAGE / 'params' / 'schema.py':
                offenders.append(f'{path.relative_to(PACKAGE)}: {call}')
    assert offenders == []


def test_a_cpu_affinity_that_is_no_cpu_list_is_refused_with_the_form():
    for good in ('', '1', '0,2-3', '0, 2-3, 2'):
        assert load_config(None, {'cpu_affinity': good}).cpu_affinity == good
    with pytest.raises(InvalidParameter) as refused:
        load_config(None, {'cpu_affinity': 'one'})
    assert str(refused.value) == ("cpu_affinity must be a list of CPUs such as '1' or '0,2-3' "
                                  "('' = any), got 'one'")
