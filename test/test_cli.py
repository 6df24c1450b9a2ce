"""``baxter_ctrl`` as users run it: JSON out, errors as one line, never a traceback."""

import json
import subprocess
import sys

from helpers import THETA0
import pytest

Q = ','.join(f'{x:.12f}' for x in THETA0)


def run(*args):
    return subprocess.run([sys.executable, '-m', 'baxter_constrained_ctrl', *args],
                          capture_output=True, text=True, timeout=120)


def test_inspect_json_has_every_documented_field():
    result = run('inspect', '--q', Q, '--json')
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    for key in ('w_M', 'w_C', 'w_C_damped'):
        assert report[key] > 0
    for key in ('grad_w_M', 'grad_w_C', 'grad_w_C_damped'):
        assert len(report[key]) == 7
    assert len(report['J_C_singular_values']) == 3
    assert report['tool_position_m'][0] == pytest.approx(0.762051 + 0.055695, abs=1e-4)
    assert len(report['constraint_jacobian']) == 1 and len(report['constraint_jacobian'][0]) == 7
    assert report['constrained_jacobian'] == 'paper'


def test_inspect_set_overrides_a_parameter():
    damped = json.loads(run('inspect', '--q', Q, '--json').stdout)
    undamped = json.loads(run('inspect', '--q', Q, '--json', '--set', 'wc_damping=0.0').stdout)
    assert undamped['w_C_damped'] == pytest.approx(undamped['w_C'])
    assert damped['w_C_damped'] < damped['w_C']
    nullspace = json.loads(run('inspect', '--q', Q, '--json',
                               '--set', 'constrained_jacobian=nullspace').stdout)
    assert nullspace['constrained_jacobian'] == 'nullspace'


@pytest.mark.parametrize('args, message', [
    (('inspect', '--q', '0,0,0'), 'shape (7,), got (3,)'),
    (('inspect', '--q', 'a,b'), '--q expects 7 comma-separated angles'),
    (('inspect', '--q', Q, '--set', 'alpha=3'), 'alpha must be in [0, 1]'),
    (('simulate', '--config', '/no/such.yaml'), 'cannot read parameter file'),
    (('sweep', '--alphas', '0:1'), '--alphas expects START:STOP:STEP'),
])
def test_errors_are_one_line_without_traceback(args, message):
    result = run(*args)
    assert result.returncode == 2
    assert message in result.stderr
    assert 'Traceback' not in result.stderr


def test_simulate_writes_its_json_report(tmp_path):
    out = tmp_path / 'r.json'
    result = run('simulate', '--controller', 'closed_form', '--set', 'duration=1.0',
                 '--json', str(out))
    assert result.returncode == 0, result.stderr
    report = json.loads(out.read_text())
    for key in ('controller', 'alpha', 'dt_s', 'steps', 'W_M', 'W_C', 'max_abs_error_mm',
                'max_constraint_velocity_mm_s', 'joint_limit_violations',
                'speed_limit_violations', 'fallbacks', 'step_time_ms'):
        assert key in report
    assert report['steps'] == 100 and report['controller'] == 'closed_form'
    assert set(report['step_time_ms']) == {'median', 'p99', 'max'}
    assert 'closed_form alpha=' in result.stdout
