"""
``baxter_ctrl`` as users run it: JSON out, bad input refused in one line, never a traceback.

Bad input (parameter files, outputs, arguments) is refused with one clear line and a
non-zero exit before any work starts. The CLI runs in-process through `cli.main`
(`helpers.cli_refuses`) unless a real process is the point: the entry point
(``python -m baxter_constrained_ctrl``), a closed pipe, Ctrl-C.
"""

import json
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import tempfile

from baxter_constrained_ctrl import cli
from baxter_constrained_ctrl.bagtools import analysis, recording
from baxter_constrained_ctrl.bagtools.analysis import analyze_bag
from baxter_constrained_ctrl.bagtools.recording import write_simulation_bag
from baxter_constrained_ctrl.errors import InvalidParameter
from baxter_constrained_ctrl.offline import pareto, simulation
from baxter_constrained_ctrl.params import load_config, read_node_parameters
from helpers import BAGS, cli_refuses, must_not_run, ROOT, THETA0, wait_until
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


def inspect_json(capsys, *args):
    """Return the report of ``baxter_ctrl inspect --q THETA0 --json args`` run in-process."""
    assert cli.main(['inspect', '--q', Q, '--json', *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_inspect_set_overrides_a_parameter(capsys):
    damped = inspect_json(capsys)
    undamped = inspect_json(capsys, '--set', 'wc_damping=0.0')
    assert undamped['w_C_damped'] == pytest.approx(undamped['w_C'])
    assert damped['w_C_damped'] < damped['w_C']
    nullspace = inspect_json(capsys, '--set', 'constrained_jacobian=nullspace')
    assert nullspace['constrained_jacobian'] == 'nullspace'


@pytest.mark.parametrize('args, message', [
    (('inspect', '--q', '0,0,0'), 'shape (7,), got (3,)'),
    (('inspect', '--q', 'a,b'), '--q expects 7 comma-separated angles'),
    (('inspect', '--q', Q, '--set', 'alpha=3'), 'alpha must be in [0, 1]'),
    (('simulate', '--config', '/no/such.yaml'), 'cannot read parameter file'),
    (('sweep', '--alphas', '0:1'), '--alphas expects START:STOP:STEP'),
])
def test_errors_are_one_line_without_traceback(capsys, args, message):
    try:
        status = cli.main(list(args))
    except SystemExit as exit_:                # what argparse refuses, it refuses so
        status = exit_.code
    err = capsys.readouterr().err
    assert status == 2
    assert message in err
    assert 'Traceback' not in err


def test_simulate_writes_its_json_report(tmp_path, capsys):
    out = tmp_path / 'r.json'
    assert cli.main(['simulate', '--controller', 'closed_form', '--set', 'duration=1.0',
                     '--json', str(out)]) == 0
    report = json.loads(out.read_text())
    for key in ('controller', 'alpha', 'dt_s', 'steps', 'W_M', 'W_C', 'max_abs_error_mm',
                'max_constraint_velocity_mm_s', 'joint_limit_violations',
                'speed_limit_violations', 'fallbacks', 'step_time_ms'):
        assert key in report
    assert report['steps'] == 100 and report['controller'] == 'closed_form'
    assert set(report['step_time_ms']) == {'median', 'p99', 'max'}
    assert 'closed_form alpha=' in capsys.readouterr().out


# --- parameter files ---------------------------------------------------------------------

def params_file(tmp_path, text, name='p.yaml'):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize('text, message', [
    ('controler_node:\n  ros__parameters:\n    alpha: 0.5\n',
     "unknown node name 'controler_node' at the top level; known: controller_node, "
     '/controller_node, mock_baxter, /mock_baxter, /**'),
    ('controller_node:\n  ros_parameters:\n    alpha: 0.5\n',
     "controller_node must map to {ros__parameters: {...}}; found 'ros_parameters'"),
    ('mock_baxter:\n  ros__parameters:\n    publish_rate_hz: 100.0\n',
     'no controller_node section (it configures only mock_baxter)'),
    ('controller_node:\n  ros__parameters:\n    rate_hz: 50\n',
     'rate_hz: 50 is an integer but rate_hz is a floating-point parameter, which ROS 2 '
     'refuses: write 50.0'),
    ('', 'no controller_node section (the file is empty)'),
    ('mock_baxter:\n  ros__parameters:\n    publish_rat_hz: 200.0\n'
     'controller_node:\n  ros__parameters:\n    alpha: 0.5\n',
     "mock_baxter: unknown parameter 'publish_rat_hz'"),
    ('controller_node:\n  ros__parameters:\n    constraint_normals: [0, 1, 0]\n',
     'constraint_normals: [0, 1, 0] holds integers'),
])
def test_parameter_files_the_node_would_refuse_are_refused_offline(tmp_path, capsys, text,
                                                                   message, monkeypatch):
    monkeypatch.setattr(simulation, 'simulate', must_not_run)
    cli_refuses(capsys, ['simulate', '--config', params_file(tmp_path, text)], message)


def test_a_slash_node_name_is_read_like_the_plain_one(tmp_path):
    path = params_file(tmp_path, '/controller_node:\n  ros__parameters:\n    alpha: 0.9\n')
    assert load_config(path).alpha == 0.9


def test_a_mock_section_is_readable_and_checked(tmp_path):
    path = params_file(tmp_path, 'mock_baxter:\n  ros__parameters:\n'
                                 '    publish_rate_hz: 200.0\n')
    assert read_node_parameters(path, 'mock_baxter') == {'publish_rate_hz': 200.0}
    assert read_node_parameters(ROOT / 'config' / 'controller.yaml',
                                'mock_baxter')['publish_rate_hz'] == 100.0
    bad = params_file(tmp_path, 'mock_baxter:\n  ros__parameters:\n    latency: -1.0\n', 'b.yaml')
    with pytest.raises(InvalidParameter, match=r'mock_baxter: latency must be in \[0, 5\]'):
        read_node_parameters(bad, 'mock_baxter')


# --- outputs checked before the work -------------------------------------------------------

@pytest.fixture
def unwritable(tmp_path):
    """Yield a directory this process cannot write in (as root, /sys)."""
    directory = tmp_path / 'read-only'
    directory.mkdir()
    directory.chmod(0o555)
    for candidate in (directory, Path('/sys')):
        try:
            with tempfile.NamedTemporaryFile(dir=candidate):
                pass
        except OSError:
            yield candidate
            break
    else:
        pytest.skip('no unwritable directory here')
    directory.chmod(0o755)


def test_simulate_outputs_are_checked_before_the_run(tmp_path, capsys, monkeypatch, unwritable):
    monkeypatch.setattr(simulation, 'simulate', must_not_run)
    cli_refuses(capsys, ['simulate', '--json', str(tmp_path / 'no' / 'd' / 'r.json')],
                f'--json {tmp_path}/no/d/r.json: the directory {tmp_path}/no/d does not exist')
    a_file = tmp_path / 'file'
    a_file.write_text('')
    cli_refuses(capsys, ['simulate', '--bag', f'{a_file}/x'], f'{a_file} is not a directory')
    cli_refuses(capsys, ['simulate', '--bag', f'{unwritable}/x'], f'cannot write in {unwritable}')
    cli_refuses(capsys, ['simulate', '--json', f'{unwritable}/r.json'],
                f'cannot write in {unwritable}')
    cli_refuses(capsys, ['simulate', '--bag', str(tmp_path)],
                f'--bag {tmp_path} exists already; give a new directory')


def test_sweep_plot_needs_an_image_suffix(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(pareto, 'sweep', must_not_run)
    cli_refuses(capsys, ['sweep', '--plot', str(tmp_path / 'f.txt')],
                'matplotlib cannot write a .txt file; give one of')


def test_analyze_plots_directory_is_checked_first(capsys, monkeypatch, unwritable):
    monkeypatch.setattr(analysis, 'analyze_bag', must_not_run)
    cli_refuses(capsys, ['analyze', str(BAGS / 'demo_qp'), '--plots', f'{unwritable}/figs'],
                f'--plots {unwritable}/figs: cannot write in {unwritable}')


def test_demo_config_and_bag_are_checked_before_any_node_starts(tmp_path, capsys,
                                                                monkeypatch, unwritable):
    from baxter_constrained_ctrl.nodes import demo
    monkeypatch.setattr(demo, 'run_demo', must_not_run)
    cli_refuses(capsys, ['demo', '--config', '/nonexistent.yaml', '--bag', str(tmp_path / 'b')],
                'cannot read parameter file /nonexistent.yaml')
    cli_refuses(capsys, ['demo', '--bag', f'{unwritable}/b'], f'cannot write in {unwritable}')
    cli_refuses(capsys, ['demo', '--bag', str(tmp_path)], 'exists already')
    cli_refuses(capsys, ['demo', '--duration', '-1', '--bag', str(tmp_path / 'b')],
                'duration must be in [0, 1e+06], got -1.0')


# --- arguments: a run shorter than a period, inspect --q, bench --node --------------------

@pytest.mark.parametrize('args', [('simulate',), ('sweep', '--alphas', '0:1:0.5')])
def test_a_run_shorter_than_one_period_is_refused(capsys, args):
    cli_refuses(capsys, [*args, '--set', 'duration=0.001'],
                'duration = 0.001 s is shorter than one control period (T = 1 / rate_hz = 0.01 s)')


def test_inspect_accepts_q_values_starting_with_a_minus(capsys):
    q = '-0.3,0.1,0.2,0.3,0.1,0.2,0.1'
    for args in (['--q', q], [f'--q={q}']):
        assert cli.main(['inspect', *args]) == 0
        assert '[-0.3000, +0.1000' in capsys.readouterr().out


def test_inspect_refuses_q_outside_the_joint_limits(capsys):
    cli_refuses(capsys, ['inspect', '--q', '100,0,0,0,0,0,0'],
                '--q is outside the joint limits [rad]: right_s0 = 100 not in [-1.7')


def test_bench_node_refuses_what_it_would_ignore_or_die_of(capsys, tmp_path):
    cli_refuses(capsys, ['bench', '--node', '--set', 'alpha=0.1'],
                'bench --node does not apply --set (it runs the QP at --rate for --duration); '
                'put the parameters in a --config file', status=2)
    cli_refuses(capsys, ['bench', '--node', '--duration', '-1'],
                '--duration must be a number of seconds > 0, got -1')
    cli_refuses(capsys, ['bench', '--node', '--rate', '0'],
                '--rate must be in (0, 2000] Hz, got 0')
    cli_refuses(capsys, ['bench', '--node', '--config', str(tmp_path / 'none.yaml')],
                'cannot read parameter file')


# --- pipes and interrupts -------------------------------------------------------------------

def test_a_closed_pipe_ends_the_output_quietly():
    inspect = subprocess.Popen([sys.executable, '-m', 'baxter_constrained_ctrl', 'inspect',
                                '--q', Q], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    inspect.stdout.close()            # `| head -0`: the reader is gone before the output
    err = inspect.stderr.read().decode()
    assert inspect.wait(timeout=60) == 141
    assert 'Traceback' not in err and 'BrokenPipeError' not in err


def test_an_interrupt_says_closed_and_readable_only_when_something_was_recorded(
        tmp_path, capsys, monkeypatch):
    def interrupted(*_, **__):
        raise KeyboardInterrupt
    monkeypatch.setattr(simulation, 'simulate', interrupted)
    assert cli.main(['simulate', '--bag', str(tmp_path / 'b')]) == 130
    assert capsys.readouterr().err == 'baxter_ctrl: interrupted; nothing was recorded\n'
    monkeypatch.undo()

    def recorded_then_interrupted(bag, config, report):
        write_simulation_bag(bag, config, report)
        raise KeyboardInterrupt
    monkeypatch.setattr(recording, 'write_simulation_bag', recorded_then_interrupted)
    bag = tmp_path / 'c'
    assert cli.main(['simulate', '--bag', str(bag), '--set', 'duration=0.05',
                     '--controller', 'closed_form']) == 130
    assert f'interrupted; what was recorded is closed and readable: {bag}' in \
        capsys.readouterr().err
    assert analyze_bag(bag)['complete'] is True


def sweep_workers(pid: int) -> dict[int, float]:
    """
    Return {pid: CPU time [s]} of the children of ``pid`` that ignore SIGINT.

    Those are the local Dask cluster's workers and multiprocessing's resource tracker.
    """
    workers = {}
    for stat in Path('/proc').glob('[0-9]*/stat'):
        try:
            fields = stat.read_text().rsplit(')', 1)[1].split()     # state, ppid, ...
            ignored = re.search(r'SigIgn:\s*([0-9a-f]+)', (stat.parent / 'status').read_text())
        except (OSError, IndexError):
            continue                            # gone meanwhile
        if int(fields[1]) == pid and ignored and int(ignored.group(1), 16) & (
                1 << (signal.SIGINT - 1)):
            workers[int(stat.parent.name)] = (int(fields[11]) + int(fields[12])) / \
                os.sysconf('SC_CLK_TCK')        # utime + stime
    return workers


def test_ctrl_c_in_a_sweep_prints_one_line():
    sweep_ = subprocess.Popen(
        [sys.executable, '-m', 'baxter_constrained_ctrl', 'sweep', '--alphas', '0:1:0.1',
         '--jobs', '2'], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True,
        # a shell's background job ignores SIGINT, and Python keeps that: undo it
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        # both workers simulating: past their start-up (imports, kernels: about 2 s of
        # CPU each), 3 s of CPU each
        wait_until(lambda: sum(cpu >= 3.0 for cpu in sweep_workers(sweep_.pid).values()) >= 2,
                   60.0, 'two workers simulating')
    finally:
        os.killpg(sweep_.pid, signal.SIGINT)    # what a terminal's Ctrl-C does: the group
    _, err = sweep_.communicate(timeout=60)
    assert sweep_.returncode == 130
    assert err.strip().splitlines() == ['baxter_ctrl: interrupted; nothing was recorded']


# --- numbers in their ranges, options only where they apply --------------------------------

@pytest.mark.parametrize('args, message', [
    (('simulate', '--plant', 'kinematic', '--seed', '-1'),
     "argument --seed: expected a whole number in [0, 2147483647], got '-1'"),
    (('simulate', '--plant', 'kinematic', '--publish-rate', '1e9'),
     "argument --publish-rate: expected a number in [1, 1000] Hz, got '1e9'"),
    (('simulate', '--plant', 'dynamic', '--latency', 'nan'),
     "argument --latency: expected a number in [0, 5] s, got 'nan'"),
    (('robustness', '--jitter', '-0.1'),
     "argument --jitter: expected a number in [0, 1] s, got '-0.1'"),
])
def test_every_number_of_the_command_line_is_checked_against_its_range(capsys, args, message):
    with pytest.raises(SystemExit) as exit_:
        cli.main(list(args))
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and message in err and 'Traceback' not in err


@pytest.mark.parametrize('args, message', [
    (('simulate', '--seed', '3'), '--seed applies to --plant kinematic or dynamic only (the '
     'synchronous plant moves in step with the controller)'),
    (('simulate', '--publish-rate', '50', '--jitter', '0.01'), '--publish-rate, --jitter apply '
     'to --plant kinematic or dynamic only'),
    (('bench', '--rate', '100'), '--rate applies to bench --node only (the offline bench times '
     'every controller)'),
    (('bench', '--duration', '5', '--controller', 'qp'), '--duration, --controller apply to '
     'bench --node only'),
    (('bench', '--goal'), '--goal applies to bench --node only'),
])
def test_an_option_that_would_be_ignored_is_refused(capsys, monkeypatch, args, message):
    from baxter_constrained_ctrl.offline import bench
    monkeypatch.setattr(simulation, 'simulate', must_not_run)
    monkeypatch.setattr(bench, 'bench_controllers', must_not_run)
    cli_refuses(capsys, args, message)


def test_bench_node_refuses_a_duration_beyond_an_hour(capsys):
    cli_refuses(capsys, ['bench', '--node', '--duration', '1e9'],
                '--duration must be at most 3600 s, got 1e+09')


# --- every output checked before the work ---------------------------------------------------

@pytest.mark.parametrize('args, work', [
    (('robustness', '--json', '/nonexistent/x.json'), 'offline.robustness.run_matrix'),
    (('bench', '--json', '/nonexistent/x.json'), 'offline.bench.bench_evaluation'),
    (('bench', '--node', '--json', '/nonexistent/x.json'), 'nodes.bench_node.bench_node'),
    (('replay', str(BAGS / 'demo_qp'), '--json', '/nonexistent/x.json'),
     'bagtools.replay.replay_bag'),
    (('analyze', str(BAGS / 'demo_qp'), '--json', '/nonexistent/x.json'),
     'bagtools.analysis.analyze_bag'),
    (('sweep', '--json', '/nonexistent/x.json'), 'offline.pareto.sweep'),
    (('export', str(BAGS / 'demo_qp'), '--out', '/proc/x'), 'bagtools.export.export_bag'),
    (('send-path', 'path.csv', '--json', '/nonexistent/x.json'), 'nodes.send_path.send_path'),
], ids=['robustness', 'bench', 'bench --node', 'replay', 'analyze', 'sweep', 'export',
        'send-path'])
def test_every_output_is_checked_before_the_work(capsys, monkeypatch, args, work):
    import importlib
    module, name = work.rsplit('.', 1)
    monkeypatch.setattr(importlib.import_module(f'baxter_constrained_ctrl.{module}'), name,
                        must_not_run)
    option = args[-2]
    cli_refuses(capsys, args, f'{option} {args[-1]}: ')


# --- with --json -, stdout is the JSON document only ----------------------------------------

def json_runs(tmp_path):
    """Return {command: fast arguments} of every command that has --json."""
    short = tmp_path / 'short.yaml'
    short.write_text('controller_node:\n  ros__parameters:\n    duration: 0.05\n')
    return {
        'inspect': ['--q', Q, '--json'],
        'simulate': ['--set', 'duration=0.05', '--controller', 'closed_form', '--json', '-'],
        'robustness': ['--configs', str(short), '--controllers', 'closed_form', '--plants',
                       'synchronous,kinematic', '--jobs', '1', '--json', '-'],
        'sweep': ['--alphas', '0:1:1', '--set', 'duration=0.05', '--jobs', '1', '--json', '-'],
        'bench': ['--set', 'duration=0.05', '--json', '-'],
        'analyze': [str(BAGS / 'demo_qp'), '--json', '-'],
        'replay': [str(BAGS / 'demo_qp'), '--json', '-'],
    }


NEEDS_A_CONTROLLER = {'send-path'}
"""Commands whose --json - test_send_path.py checks against a running controller."""


def commands_with_json():
    sub = next(a for a in cli.build_parser()._actions
               if isinstance(a, cli.argparse._SubParsersAction))
    return sorted(name for name, parser in sub.choices.items()
                  if any('--json' in a.option_strings for a in parser._actions)
                  and name not in NEEDS_A_CONTROLLER)


def test_every_command_with_json_is_checked_below(tmp_path):
    assert sorted(json_runs(tmp_path)) == commands_with_json()


@pytest.mark.parametrize('command', commands_with_json())
def test_json_on_stdout_is_the_document_only(tmp_path, capsys, command):
    status = cli.main([command, *json_runs(tmp_path)[command]])
    out, err = capsys.readouterr()
    assert status in (0, 1), err                  # 1: the sample bag's replay disagrees
    assert isinstance(json.loads(out), dict), out  # nothing else on stdout
    assert 'Traceback' not in err


def test_bench_node_json_on_stdout_is_the_document_only():
    # the nodes and the floor run as children: nothing of theirs may reach the JSON either
    done = run('bench', '--node', '--duration', '1', '--rate', '100', '--json', '-')
    assert done.returncode == 0, done.stderr[-3000:]
    assert json.loads(done.stdout)['periods_expected'] == 100
    assert 'bench --node: ' in done.stderr


def test_bench_node_goal_reports_the_step_with_and_without_the_goal():
    # no timing asserted: only that both figures and the offline step are there
    done = run('bench', '--node', '--duration', '3', '--rate', '100', '--goal', '--json', '-')
    assert done.returncode == 0, done.stderr[-3000:]
    result = json.loads(done.stdout)
    assert {'path_step', 'goal_step', 'result', 'error'} <= set(result['goal'])
    assert result['goal']['error'] == '', result['goal']
    assert {'step', 'step_paced'} <= set(result['offline'])
    assert result['live_over_offline_step'] > 0.0 and 'work' in result['floor']


# --- simulate: a start outside the limits, a run that lost its path -------------------------

def test_simulate_refuses_a_start_outside_the_joint_limits(capsys, monkeypatch):
    cli_refuses(capsys, ['simulate', '--set', 'initial_joint_positions=[3.0, 0.0, 0.0, 0.0, 0.0,'
                         ' 0.0, 0.0]'], 'initial_joint_positions is outside the joint limits '
                '[rad]: right_s0 = 3 not in [-1.7000, 1.7000]')
    cli_refuses(capsys, ['simulate', '--plant', 'kinematic', '--set', 'initial_joint_positions='
                         '[0.0, 0.0, 0.0, 0.0, 0.0, 3.0, 0.0]'], 'right_w1 = 3 not in')


def test_simulate_says_why_tracking_was_lost_and_fails(capsys):
    # a point constraint at the elbow (m = 3, k = 4): J_er is singular from the start, the
    # controller halts and the arm stands while the path moves on
    point = 'constraint_normals=[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0]'
    assert cli.main(['simulate', '--set', 'duration=0.2', '--set', point]) == 1
    out = capsys.readouterr().out
    assert ('tracking lost: the controller halted at t = 0.00 s: smallest singular value of '
            'J_C / J_er 0 m < 0.001 m (20 periods halted)') in out
    assert cli.main(['simulate', '--set', 'duration=0.2', '--set', point, '--json', '-']) == 1
    said = capsys.readouterr()
    assert json.loads(said.out)['tracking_lost'].startswith('the controller halted at t = 0.00')
    assert 'tracking lost: ' in said.err


def test_help_into_a_closed_pipe_ends_quietly():
    for args in (['--help'], ['simulate', '--help']):
        helped = subprocess.Popen([sys.executable, '-m', 'baxter_constrained_ctrl', *args],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        helped.stdout.close()             # `| head -0`: the reader is gone before the output
        err = helped.stderr.read().decode()
        assert helped.wait(timeout=60) in (0, 141), err       # argparse's own write, or ours
        assert 'Traceback' not in err and 'BrokenPipeError' not in err


# --- the constraint plane in the base frame: inspect prints it, simulate refuses a miss ---

def test_inspect_prints_c_and_the_plane_normals_in_the_base_frame(capsys):
    report = inspect_json(capsys)
    assert report['constraint_plane_point_m'] == pytest.approx(report['constraint_position_m'])
    assert report['constraint_plane_normals'][0] == pytest.approx(
        report['constraint_normals_base'][0])
    assert report['start_refusal'] == ''
    plane = ['--set', 'constraint_plane_point=[0.5, 0.0, 0.0]',
             '--set', 'constraint_plane_normals=[0.0, 0.0, 2.0]']
    assert cli.main(['inspect', '--q', Q, *plane]) == 0
    out = capsys.readouterr().out
    c_mm = ', '.join(f'{x * 1e3:.1f}' for x in report['constraint_position_m'])
    assert f'C position [mm]         [{c_mm}]  (base frame)' in out
    assert 'constraint plane (given):' in out
    assert 'normals H_B           [+0.0000, +0.0000, +1.0000]  (base frame)' in out
    assert (f"C is {report['constraint_position_m'][2] * 1e3:.1f} mm from constraint_plane "
            '(constraint_tolerance 1 mm)') in out


def test_simulate_refuses_a_plane_that_misses_c(capsys):
    start = inspect_json(capsys)
    normal = start['constraint_normals_base'][0]
    point = [x + 0.0123 * n for x, n in zip(start['constraint_position_m'], normal)]
    cli_refuses(capsys, ['simulate', '--set', f'constraint_plane_point={point}', '--set',
                         f'constraint_plane_normals={normal}'],
                'C is 12.3 mm from constraint_plane (constraint_tolerance 1 mm)')
