"""
``baxter_ctrl demo``: mock_baxter and controller_node as separate processes over DDS, recorded.

One demo, run as a user runs it on Baxter's own interface (``--command-type
baxter_joint_command``): 10 s of the paper trajectory recorded into a rosbag2 MCAP bag,
then checked from the bag (the tracking error, the constraint velocity recomputed from
the recorded joint states, the limits, the last command being zero after the controller
is stopped) and from what the command printed. Demos that are interfered with (the mock
frozen, the demo interrupted or killed) run on their own, with the default command
type; the demo's nodes must never outlive it, and what it recorded must stay readable.
"""

import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

from baxter_constrained_ctrl.bagtools.analysis import (analyze_bag, analyze_run, collect,
                                                       run_config, SETTLE_S)
from baxter_constrained_ctrl.bagtools.bagio import read_bag
from baxter_constrained_ctrl.bagtools.replay import replay_bag
from baxter_constrained_ctrl.errors import BagError, BaxterCtrlError
from baxter_constrained_ctrl.interface import Metric
from baxter_constrained_ctrl.nodes.demo import (_parameter_file, _wait_until_done, run_demo,
                                                START_RETRIES)
from baxter_constrained_ctrl.resources import config_path
from baxter_constrained_ctrl.task import ToolPathGoal
from helpers import ARM_LAG, record_row, wait_until
from mcap.reader import make_reader
import numpy as np
import pytest
from rclpy.task import Future
import yaml

COMMANDS = '/robot/limb/right/joint_command'
DEMO = [sys.executable, '-m', 'baxter_constrained_ctrl', 'demo']


@pytest.fixture(scope='module')
def demo_run(tmp_path_factory):
    """
    Run ``baxter_ctrl demo`` for 10 s on Baxter's JointCommand; return (process, analysis, bag).

    qp_time_limit 0: the live QP's wall-clock budget would turn a preemption of this
    loaded machine into a fallback, and this run checks the QP itself (the budget has its
    own test in test_qp.py). The analysis is None if the demo left no closed bag.
    """
    bag = tmp_path_factory.mktemp('demo') / 'bag'
    done = subprocess.run([*DEMO, '--command-type', 'baxter_joint_command', '--duration', '10',
                           '--set', 'qp_time_limit=0', '--bag', str(bag)],
                          capture_output=True, text=True, timeout=180, env=dict(os.environ))
    result = analyze_bag(bag) if (bag / 'metadata.yaml').is_file() else None
    return done, result, bag


def test_tracks_the_paper_trajectory_over_dds(demo_run):
    done, result, _ = demo_run
    assert done.returncode == 0, done.stderr[-3000:]
    assert result['duration_s'] >= 9.5
    assert result['max_abs_error_mm'] <= 5.0
    # recomputed from the recorded joint states: the world anchor (the default) holds C
    # on the plane of the start pose to a tenth of a millimetre (FORMULATION section 9)
    assert result['constraint_anchor'] == 'world'
    assert result['max_constraint_error_mm'] <= 0.1
    # and from the velocities: C moves along the plane's normal only by the feedback
    # -k_c g (k_c = 10 1/s), plus second-order terms of a state some milliseconds old
    assert result['max_constraint_velocity_mm_s'] <= 0.5 + 10.0 * result['max_constraint_error_mm']
    assert result['max_constraint_velocity_fd_mm_s'] <= \
        0.5 + 10.0 * result['max_constraint_error_mm']
    assert result['joint_limit_violations'] == 0 and result['speed_limit_violations'] == 0
    # every command the arm was sent: finite, and within a T of the one before (10 rad/s^2)
    assert result['non_finite_commands'] == 0 and result['acceleration_violations'] == 0
    assert result['failed'] == []
    assert result['fallbacks'] == 0
    assert result['command_rate_hz'] == pytest.approx(100.0, rel=0.05)
    assert result['disagreement']['tool_position_mm'] < 1e-9


def test_the_bag_is_readable_by_mcap_and_ends_with_a_zero_command(demo_run):
    done, _, bag = demo_run
    assert done.returncode == 0, done.stderr[-3000:]
    files = list(bag.glob('*.mcap'))
    assert len(files) == 1
    with open(files[0], 'rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {c.topic for c in summary.channels.values()}
        assert '/robot/joint_states' in topics and '/diagnostics' in topics
        assert summary.statistics.message_count > 1000
        assert {s.encoding for s in summary.schemas.values()} == {'ros2msg'}
    commands = [m.msg for m in read_bag(bag, [COMMANDS])]
    assert np.abs(commands[len(commands) // 2].command).max() > 0
    np.testing.assert_array_equal(commands[-1].command, 0.0)


def test_the_demo_runs_with_a_command_type_other_than_the_default(demo_run):
    # it once waited 33 s and named the wrong cause: the mock now takes the controller's
    # command type from the demo, and the demo prints the analysis of its bag
    done, result, _ = demo_run
    assert done.returncode == 0, done.stderr[-2000:]
    summary = [line for line in done.stdout.splitlines() if not line.startswith('[')]
    assert any(line.startswith(f"run of {result['duration_s']:.1f} s") for line in summary), \
        summary
    assert any('QP fallbacks 0' in line for line in summary), summary
    record_row('`baxter_ctrl demo --duration 10 --command-type baxter_joint_command`', 1,
               'runs, recorded, analysed', 'exit 0, "run of 10.0 s", commands as JointCommand')


@pytest.mark.parametrize('command_type', ['float64_array', 'joint_state',
                                          'baxter_joint_command'])
def test_the_mock_is_given_the_controllers_command_interface(command_type):
    text, config = _parameter_file(config_path('controller'), 3.0,
                                   {'command_type': command_type})
    mock = yaml.safe_load(text)['mock_baxter']['ros__parameters']
    assert config.command_type == command_type
    assert mock['command_type'] == command_type
    assert mock['command_topic'] == config.resolved_command_topic


def test_the_demo_runs_with_joint_commands(demo_run):
    done, _, bag = demo_run
    assert done.returncode == 0, done.stderr[-3000:]
    commands = [m.msg for m in read_bag(bag, [COMMANDS])]
    assert all(m.mode == 2 for m in commands) and any(np.any(m.command) for m in commands)
    assert not np.any(commands[-1].command)
    states = [m.msg for m in read_bag(bag, ['/robot/state'])]
    assert states and all(s.enabled for s in states)


class StartClient:
    """The controller's ~/start as the demo sees it: answers given in order, at once."""

    def __init__(self, recorder, answers):
        self.recorder, self.answers, self.calls = recorder, list(answers), 0

    def service_is_ready(self):
        return True

    def call_async(self, request):
        from std_srvs.srv import Trigger
        self.calls += 1
        success, message = self.answers.pop(0)
        self.recorder.finished = success            # the run ends once it started
        future = Future()
        future.set_result(Trigger.Response(success=success, message=message))
        return future


class Recorder:
    """What the demo reads of its recorder: everything heard, nothing stopped."""

    def __init__(self, answers):
        self.finished, self.stops, self.faults = False, [], set()
        self.writer = type('Writer', (), {'count': 0})()
        self.client = StartClient(self, answers)

    def hears_everything(self):
        return True

    def waiting_for(self):
        return "the controller's faults: stale_input"

    def create_client(self, kind, name):
        return self.client


def test_a_start_refused_for_want_of_a_fresh_joint_state_is_asked_again():
    # the controller may hear the mock later than the recorder does
    stale = (False, 'no fresh valid joint state to start from')
    recorder, said = Recorder([stale, stale, (True, 'tracking started')]), []
    assert _wait_until_done(recorder, [], 1.0, said.append) == 0
    assert recorder.client.calls == 3
    assert said[:2] == ['demo: the controller has no fresh joint state yet; asking again '
                        f'({n} of at most {START_RETRIES})' for n in (1, 2)]
    recorder = Recorder([stale] * (START_RETRIES + 1))
    with pytest.raises(BaxterCtrlError, match='the controller refused to start: no fresh valid '
                       'joint state to start from'):
        _wait_until_done(recorder, [], 1.0, said.append)
    assert recorder.client.calls == START_RETRIES + 1
    with pytest.raises(BaxterCtrlError, match='refused to start: cannot start: singular'):
        _wait_until_done(Recorder([(False, 'cannot start: singular')]), [], 1.0, said.append)


def test_a_start_that_never_comes_says_what_the_demo_waited_for(monkeypatch):
    from baxter_constrained_ctrl.nodes import demo
    monkeypatch.setattr(demo, 'STARTUP_TIMEOUT_S', 0.2)
    recorder = Recorder([])
    recorder.hears_everything = lambda: False
    with pytest.raises(BaxterCtrlError, match=r'tracking did not start within 0.3 s: waiting '
                       r"for the controller's faults: stale_input"):
        _wait_until_done(recorder, [], 0.1, print)


def test_the_demo_waits_for_the_first_joint_state_of_a_mock_slow_to_come_up(tmp_path):
    # the mock's first joint state 2 s after its start: the controller has none before
    said = []
    result = run_demo(None, 1.0, str(tmp_path / 'bag'), {'qp_time_limit': 0.0},
                      log=said.append, mock_overrides={'first_state_delay': 2.0})
    assert result['duration_s'] >= 0.95 and result['complete'] and result['runs'] == 1
    assert 'demo: tracking started from the current pose' in said
    assert result['joint_limit_violations'] == 0 and result['speed_limit_violations'] == 0


# --- demos interfered with ----------------------------------------------------------------

def test_the_task_pauses_and_resumes_on_its_path_when_the_joint_states_stop(tmp_path):
    # the mock frozen for 0.4 s, 2 s into tracking (as when this machine stalls): the
    # controller pauses the task on stale input and resumes it on the same path once the
    # joint states are back; nobody starts it again
    pids, freezes = [], []

    def freeze():
        os.kill(pids[0], signal.SIGSTOP)
        time.sleep(0.4)                                  # the stimulus: frozen for 0.4 s
        os.kill(pids[0], signal.SIGCONT)

    def log(text):
        if 'started (pids ' in text:                     # mock_baxter first
            pids.extend(int(p) for p in text.split('(pids ')[1].split(')')[0].split(', '))
        if text.startswith('demo: tracking started') and not freezes:
            freezes.append(threading.Timer(2.0, freeze))
            freezes[0].start()
    result = run_demo(None, 5.0, str(tmp_path / 'bag'), {'qp_time_limit': 0.0}, log=log)
    freezes[0].join()
    assert result['restarts'] == 0 and result['runs'] == 1
    assert result['duration_s'] >= 5.0 + 0.2            # the 5 s path, and the pause
    assert result['max_constraint_error_mm'] <= 0.2
    # the arm coasted on its last command until the mock's command timeout: within the
    # path tolerance of where the task stood, and caught up since
    assert result['max_abs_error_after_settle_mm'] <= 5.0
    assert result['joint_limit_violations'] == 0 and result['speed_limit_violations'] == 0
    # the replay rebuilds the pause (the task clock stood still, the loop's did not)
    replay = replay_bag(tmp_path / 'bag')
    assert replay['runs'] == replay['runs_replayed'] == 1
    assert replay['max_abs_difference_rad_s'] < 1e-6 < replay['max_abs_recorded_rad_s']


def test_stalls_of_the_controller_itself_neither_halt_nor_restart_the_task(tmp_path):
    # the controller process stopped 100 ms, 2 s into tracking, and 300 ms, 2 s later, as
    # a stall of the computer would: the joint states that came meanwhile are taken
    # first, so the task goes on on its path; it never restarts from its beginning
    pids, stalls = [], []

    def stall():
        for seconds in (0.1, 0.3):
            os.kill(pids[1], signal.SIGSTOP)
            time.sleep(seconds)                          # the stimulus: the stall
            os.kill(pids[1], signal.SIGCONT)
            time.sleep(2.0)

    def log(text):
        if 'started (pids ' in text:                     # mock_baxter, controller_node
            pids.extend(int(p) for p in text.split('(pids ')[1].split(')')[0].split(', '))
        if text.startswith('demo: tracking started') and not stalls:
            stalls.append(threading.Timer(2.0, stall))
            stalls[0].start()
    result = run_demo(None, 7.0, str(tmp_path / 'bag'), {'qp_time_limit': 0.0}, log=log)
    stalls[0].join()
    assert result['restarts'] == 0 and result['runs'] == 1
    assert result['max_abs_error_after_settle_mm'] <= 3.0
    assert result['max_constraint_error_mm'] <= 0.2 and result['failed'] == []
    assert replay_bag(tmp_path / 'bag')['runs'] == 1
    record_row('controller process stopped 100 ms, then 300 ms', 1,
               'no restart; the task goes on on its path', 'max |e| after 1 s '
               f"{result['max_abs_error_after_settle_mm']:.2f} mm, one run")


def test_an_interrupted_demo_leaves_a_readable_bag(tmp_path):
    bag = tmp_path / 'interrupted'
    log = tmp_path / 'demo.log'                 # a file: a pipe nobody reads would fill
    with open(log, 'w') as out:
        demo = subprocess.Popen([*DEMO, '--duration', '30', '--bag', str(bag)],
                                stdout=out, stderr=subprocess.STDOUT, text=True,
                                env=dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST'))
    # interrupted while tracking, once 1.5 s of joint states are in closed chunks
    wait_until(lambda: demo.poll() is not None or 'tracking started' in log.read_text()
               and recorded_span_s(bag) >= 1.5, 90.0, lambda: 'tracking and 1.5 s of joint '
               f'states recorded; the demo said:\n{log.read_text()[-2000:]}', poll_s=0.1)
    assert demo.poll() is None, log.read_text()[-2000:]
    # both nodes run with the bag's parameters.yaml on their command lines
    assert sorted(nodes_started_with(bag / 'parameters.yaml')) == [
        'controller_node', 'mock_baxter'], log.read_text()
    demo.send_signal(signal.SIGTERM)
    demo.wait(timeout=60)
    output = log.read_text()
    assert demo.returncode == 130, output
    assert 'Traceback' not in output
    assert (bag / 'metadata.yaml').is_file()
    states = list(read_bag(bag, ['/robot/joint_states']))
    assert len(states) > 100
    # the nodes were stopped too: nothing of the demo keeps running
    assert nodes_started_with(bag / 'parameters.yaml') == []


def nodes_started_with(params):
    """Return the package's nodes whose command line names the parameter file ``params``."""
    # argv from /proc, whole: ``ps`` cuts its lines at the terminal's width
    nodes = []
    for cmdline in Path('/proc').glob('[0-9]*/cmdline'):
        try:
            argv = cmdline.read_bytes().decode(errors='replace').split('\0')
        except OSError:                        # the process ended meanwhile
            continue
        modules = [a for a in argv if a.startswith('baxter_constrained_ctrl.nodes.')]
        if str(params) in argv and modules:
            nodes.append(modules[0].rsplit('.', 1)[1])
    return nodes


def command_line(pid: int) -> str:
    """Return the command line of ``pid``, '' if it is gone."""
    try:
        return Path(f'/proc/{pid}/cmdline').read_bytes().replace(b'\0', b' ').decode()
    except OSError:
        return ''


def recorded_span_s(bag: Path) -> float:
    """Return the span [s] of the joint states readable in ``bag`` while it is written."""
    stamps = []
    try:
        for m in read_bag(bag, ['/robot/joint_states']):
            stamps.append(m.timestamp_ns)
    except BagError:
        pass                                  # not closed: what is there so far
    return (stamps[-1] - stamps[0]) * 1e-9 if len(stamps) > 1 else 0.0


def running(pid: int) -> bool:
    """Whether ``pid`` is a live process (not gone, not a zombie)."""
    try:
        return Path(f'/proc/{pid}/stat').read_text().split()[2] != 'Z'
    except OSError:
        return False


def test_the_demo_s_nodes_die_with_it_even_by_sigkill(tmp_path):
    # the output goes to a file: a pipe nobody reads any more would fill and block the nodes
    log = tmp_path / 'demo.log'
    with open(log, 'w') as out:
        demo = subprocess.Popen([*DEMO, '--duration', '20', '--bag', str(tmp_path / 'bag')],
                                stdout=out, stderr=subprocess.STDOUT, env=dict(os.environ))
    pids = []

    def started():
        for line in log.read_text().splitlines():
            if 'started (pids' in line:
                pids[:] = [int(p) for p in line.split('(pids ')[1].split(')')[0].split(', ')]
        return pids
    wait_until(lambda: demo.poll() is not None or started(), 90.0,
               lambda: 'the demo starting its nodes; it said:\n' + log.read_text()[-2000:],
               poll_s=0.1)
    assert len(pids) == 2, log.read_text()[-2000:]
    # kill it once 2 s of joint states are in closed chunks
    wait_until(lambda: demo.poll() is not None or recorded_span_s(tmp_path / 'bag') >= 2.0,
               90.0, lambda: '2 s of joint states recorded; the demo said:\n'
               + log.read_text()[-2000:], poll_s=0.2)
    assert demo.poll() is None, log.read_text()[-2000:]
    demo.send_signal(signal.SIGKILL)
    demo.wait()
    try:
        wait_until(lambda: not any(running(p) for p in pids), 15.0,
                   'both nodes exiting after the demo was killed', poll_s=0.1)
    finally:
        alive = {p: command_line(p) for p in pids if running(p)}
        for p in alive:
            os.kill(p, signal.SIGKILL)
    assert alive == {}
    assert (tmp_path / 'bag' / 'parameters.yaml').is_file()       # no temporary directory
    # what was recorded up to the last half-second chunk is there to read
    states = []
    with pytest.raises(BagError, match='not closed|cut off'):
        for m in read_bag(tmp_path / 'bag', ['/robot/joint_states']):
            states.append(m.timestamp_ns)
    assert len(states) > 100 and (states[-1] - states[0]) * 1e-9 > 1.0
    record_row('demo killed with SIGKILL', 1, 'both nodes exit (parent-death signal), '
               'the bag readable', f'both nodes exited; {len(states)} joint states read '
               'back from the killed recording')


def test_demo_path_sends_the_file_as_a_goal_instead_of_the_figure_8(tmp_path):
    path = tmp_path / 'path.csv'
    path.write_text('t,x,y,z\n0,0,0,0\n1.5,0,0,0.005\n3,0,0,0.01\n')
    bag = tmp_path / 'bag'
    done = subprocess.run([*DEMO, '--path', str(path), '--bag', str(bag)], capture_output=True,
                          text=True, timeout=180, env=dict(os.environ))
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-3000:]
    assert 'demo: sending the path as a FollowToolPath goal (2 points, 3 s)' in done.stdout
    assert done.stdout.strip().splitlines()[-1].startswith('SUCCESSFUL'), done.stdout[-2000:]
    parameters = yaml.safe_load((bag / 'parameters.yaml').read_text())
    assert parameters['controller_node']['ros__parameters']['autostart'] is False
    assert analyze_bag(bag)['duration_s'] < 10.0            # the goal's run, not the 40 s one


def on_time_figures(bag: Path, gap_s: float = 0.05,
                    recovery_s: float = 0.5) -> tuple[float, float, float]:
    """
    Return max |e| after settle and max C off its plane [mm] where both nodes ran on time.

    Left out, from the joint states the bag recorded: from each gap of more than
    ``gap_s`` between the mock's states (a stall of the mock) to ``recovery_s`` after it,
    and each pause of the task (the controller starved of joint states) from
    ``joint_state_timeout`` before it to ``recovery_s`` after it. Also the share of the
    run's samples that remain.
    """
    config = run_config(bag)
    data = collect(read_bag(bag), list(config.joints), config.joint_state_topic,
                   config.resolved_command_topic)
    origin = min(data.states)
    stamps = (np.array(sorted(data.states)) - origin) * 1e-9
    windows = [(a, b + recovery_s) for a, b in zip(stamps[:-1], stamps[1:]) if b - a > gap_s]
    paused = [((t - origin) * 1e-9, m.get(Metric.PAUSED_S, 0.0)) for t, m in data.metrics]
    windows += [(t - (p - p_before) - config.joint_state_timeout, t + recovery_s)
                for (_, p_before), (t, p) in zip(paused, paused[1:]) if p > p_before]
    _, series = analyze_run(data, config)

    def on_time(times):
        times = np.asarray(times)
        return ~np.any([(a <= times) & (times <= b) for a, b in windows] or [False], axis=0)
    times, errors = series['times_s'], series['error_times_s']
    judged = on_time(times) & ~np.isnan(series['constraint_error_mm'])
    settled = on_time(errors) & (errors >= errors[0] + SETTLE_S)
    return (float(np.abs(series['errors_mm'][settled]).max()),
            float(series['constraint_error_mm'][judged].max()), float(judged.mean()))


SQUARE = ToolPathGoal(np.array([5.0, 10.0, 15.0, 20.0]),
                      np.array([[0, -0.05, 0], [0, -0.05, 0.05], [0, 0, 0.05], [0, 0, 0]]),
                      np.full((4, 3), np.nan), relative=True)
"""A 5 cm square in the y-z plane over 20 s, its corners relative to where the tool is."""


@pytest.mark.parametrize('plant', ['kinematic', 'dynamic'])
def test_a_square_goal_over_dds_succeeds_and_the_bag_agrees_with_its_result(tmp_path, plant):
    # mock_baxter (its own process, its own clock) as the arm, the controller told of its
    # servos' lag (ARM_LAG); the result against the recorded joint states, recomputed by
    # analyze
    result = run_demo(None, None, str(tmp_path / 'bag'),
                      {'qp_time_limit': 0.0, **ARM_LAG[plant]}, log=lambda line: None,
                      mock_overrides={'plant': plant}, goal=SQUARE)
    print(f"{plant}: C {result['max_constraint_error_mm']:.4g} mm, max |e| after settle "
          f"{result['max_abs_error_after_settle_mm']:.4g} mm")
    goal = result['goal']
    assert goal['code'] == 'SUCCESSFUL', goal
    # judged where both nodes ran on time (on_time_figures); the whole run, stalls of a
    # loaded machine included, within twice that (a 0.3 s stall paused the task: C 0.198
    # mm, the arm coasting on its last command meanwhile; a 66 ms stall of the mock took
    # the dynamic arm to 1.59 mm, 1.11-1.22 mm in quiet runs)
    error_mm, constraint_mm, share = on_time_figures(tmp_path / 'bag')
    print(f'{plant}: on time ({share:.0%} of the run): C {constraint_mm:.4g} mm, max |e| '
          f'after settle {error_mm:.4g} mm')
    assert share > 0.5, f'the machine disturbed {1 - share:.0%} of the run: nothing to judge'
    # the tool within its band and a half; C on its start plane, both plants (the dynamic
    # arm reached 0.066-0.070 mm; 0.11-0.125 with no lag estimate)
    assert error_mm <= 1.5 and constraint_mm <= 0.1
    assert result['max_abs_error_after_settle_mm'] <= 3.0
    assert result['max_constraint_error_mm'] <= 0.2
    (record,) = result['goals']
    assert record['error_code'] == 0 and record['periods'] > 1900
    assert record['agreement'] <= 0.01, record                    # every figure within 1 %
    assert goal['max_error_mm'] == pytest.approx(record['result']['max_error_mm'])
