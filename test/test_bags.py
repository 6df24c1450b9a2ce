"""rosbag2 MCAP bags: written and read back, analysed, replayed, interrupted, damaged."""

import json
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time
from types import SimpleNamespace

from baxter_constrained_ctrl.bagtools.analysis import analyze_bag, run_starts, RunData
from baxter_constrained_ctrl.bagtools.bagio import BagWriter, joint_state, read_bag, topics_for
from baxter_constrained_ctrl.bagtools.recording import write_simulation_bag
from baxter_constrained_ctrl.bagtools.replay import _halts, replay_bag
from baxter_constrained_ctrl.errors import BagError
from baxter_constrained_ctrl.offline.simulation import simulate
from baxter_constrained_ctrl.params import load_config
from helpers import default_config
from mcap.reader import make_reader
import numpy as np
from pin_reference import Reference
import pytest
from ros_probe import ARM
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores
import yaml

BAGS = Path(__file__).resolve().parent.parent / 'bags'
SAMPLES = ['demo_qp', 'demo_closed_form']


def test_written_bag_reads_back_with_rosbags_and_mcap(tmp_path):
    bag = tmp_path / 'bag'
    names = ['right_s0', 'right_s1']
    with BagWriter(bag) as writer:
        for i in range(50):
            t = 1_700_000_000_000_000_000 + i * 10_000_000
            writer.write_message('/robot/joint_states', t, joint_state(t, names, [0.1 * i, 2.0]))
    with Reader(bag) as reader:
        assert reader.message_count == 50
        assert [c.msgtype for c in reader.connections
                if c.topic == '/robot/joint_states'] == ['sensor_msgs/msg/JointState']
    positions = [m.msg.position[0] for m in read_bag(bag)]
    np.testing.assert_allclose(positions, 0.1 * np.arange(50))
    with open(next(bag.glob('*.mcap')), 'rb') as f:
        reader = make_reader(f)
        assert reader.get_summary().statistics.message_count == 50
        assert reader.get_header().profile == 'ros2'


def test_metadata_is_what_rosbag2_jazzy_writes(tmp_path):
    config = default_config(duration=0.5)
    bag = tmp_path / 'sim'
    write_simulation_bag(bag, config, simulate(config, 'closed_form', keep_records=True))
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    expected = topics_for(config)            # the run's own topics, command as Float64
    assert set(topics) == set(expected)
    for name, entry in topics.items():
        meta = entry['topic_metadata']
        assert meta['type'] == expected[name] and meta['serialization_format'] == 'cdr'
        assert meta['offered_qos_profiles'][0]['reliability'] == 'reliable'
        assert meta['type_description_hash'].startswith('RIHS01_')
    assert info['message_count'] == sum(t['message_count'] for t in topics.values())
    assert topics['/robot/joint_states']['message_count'] == 50
    assert info['duration']['nanoseconds'] == 490_000_000          # 50 samples, T = 10 ms
    assert info['relative_file_paths'] == ['sim.mcap']


def test_simulated_bag_analyses_like_the_simulation_and_replays_exactly(tmp_path):
    config = default_config(duration=2.0, scaling='raw')
    report = simulate(config, 'qp', keep_records=True)
    bag = tmp_path / 'sim'
    write_simulation_bag(bag, config, report)
    result = analyze_bag(bag)
    assert result['W_M'] == pytest.approx(report.W_M, rel=1e-12)
    assert result['W_C'] == pytest.approx(report.W_C, rel=1e-12)
    assert result['max_abs_error_mm'] == pytest.approx(report.max_abs_error_mm, rel=1e-9)
    assert result['complete'] and result['disagreement']['tool_position_mm'] == 0.0
    assert replay_bag(bag)['max_abs_difference_rad_s'] == 0.0
    other = replay_bag(bag, overrides={'alpha': 1.0})
    assert other['max_abs_difference_rad_s'] > 1e-3            # alpha matters


@pytest.mark.parametrize('name', SAMPLES)
def test_sample_bags_give_the_figures_stored_beside_them(name):
    # A regression guard only: the stored figures were written by this same analysis code,
    # so this catches a change of behaviour, not an error that was there when they were
    # written (the independent check is the next test).
    stored = json.loads((BAGS / f'{name}.analysis.json').read_text())
    result = analyze_bag(BAGS / name)
    for key in ('W_M', 'W_C', 'max_abs_error_mm', 'max_constraint_velocity_mm_s',
                'samples', 'commands', 'joint_limit_violations', 'speed_limit_violations'):
        assert result[key] == pytest.approx(stored[key], rel=1e-9), key
    assert result['max_abs_error_mm'] <= 5.0


def read_sample_independently(name):
    """Return the arm's joint states {stamp ns: q} and the tool-position stamps (rosbags)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    states, tracked = {}, []
    with Reader(BAGS / name) as reader:
        for connection, _, raw in reader.messages():
            if connection.topic not in ('/robot/joint_states', '/controller_node/tool_position'):
                continue
            msg = store.deserialize_cdr(raw, connection.msgtype)
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            if connection.topic == '/robot/joint_states':
                names = list(msg.name)
                states[stamp] = np.array([msg.position[names.index(j)] for j in ARM])
            else:
                tracked.append(stamp)
    return states, tracked


@pytest.mark.parametrize('name', SAMPLES)
def test_sample_bags_W_M_is_what_pinocchio_gives_from_the_recorded_joint_states(name):
    # independent of the package: the bag read with rosbags, w_M = sqrt(det(J_C J_C^T))
    # from Pinocchio and the URDF directly, the rectangle rule over the recorded stamps
    # of the tracked span (the last sample gets the period before it)
    states, tracked = read_sample_independently(name)
    stamps = np.array([s for s in sorted(states) if min(tracked) <= s <= max(tracked)])
    dt = np.diff(stamps) * 1e-9
    dt = np.append(dt, dt[-1])
    reference = Reference()
    W_M = sum(reference.w_M(states[s]) * d for s, d in zip(stamps, dt))
    assert stamps.size >= 795                      # 8 s at 100 Hz, every state in the span
    result = analyze_bag(BAGS / name)
    assert result['samples'] == stamps.size
    assert result['W_M'] == pytest.approx(W_M, rel=1e-12)


@pytest.mark.parametrize('name', SAMPLES)
def test_replaying_a_sample_bag_with_its_own_settings_reproduces_its_commands(name):
    result = replay_bag(BAGS / name)
    assert result['periods'] >= 700
    assert result['max_abs_difference_rad_s'] <= 1e-9
    assert result['max_abs_recorded_rad_s'] > 0.01


def damaged_copy(tmp_path, how, keep=0.5):
    bag = tmp_path / 'damaged'
    shutil.copytree(BAGS / 'demo_qp', bag)
    mcap = next(bag.glob('*.mcap'))
    size = mcap.stat().st_size
    with open(mcap, 'r+b') as f:
        if how == 'truncate':
            f.truncate(int(size * keep))
        else:
            f.seek(int(size * 0.75))
            f.write(b'\x00\xff' * 3000)
    return bag


def test_a_bag_cut_off_in_its_first_chunk_gives_a_clear_error(tmp_path):
    bag = damaged_copy(tmp_path, 'truncate', keep=0.01)     # less than half a second
    with pytest.raises(BagError, match='cut off or corrupt'):
        analyze_bag(bag)
    result = subprocess.run([sys.executable, '-m', 'baxter_constrained_ctrl', 'analyze',
                             str(bag)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and 'Traceback' not in result.stderr
    assert 'cut off or corrupt' in result.stderr


def test_a_bag_cut_off_at_half_is_analysed_up_to_the_cut(tmp_path):
    # the demo writes half-second chunks: what was recorded before the cut is kept
    result = analyze_bag(damaged_copy(tmp_path, 'truncate', keep=0.5))
    assert result['complete'] is False and 'cut off or corrupt' in result['read_error']
    assert 300 < result['samples'] < 500               # of 801 joint states


def test_corrupt_bag_is_analysed_as_far_as_it_reads(tmp_path):
    result = analyze_bag(damaged_copy(tmp_path, 'corrupt'))
    assert result['complete'] is False and 'read_error' in result
    assert result['samples'] > 100


def test_not_a_bag_is_refused(tmp_path):
    with pytest.raises(BagError, match='not a directory'):
        analyze_bag(tmp_path / 'missing')
    with pytest.raises(BagError, match='no .mcap file'):
        analyze_bag(tmp_path)


def test_an_interrupted_demo_leaves_a_readable_bag(tmp_path):
    bag = tmp_path / 'interrupted'
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    demo = subprocess.Popen([sys.executable, '-m', 'baxter_constrained_ctrl', 'demo',
                             '--duration', '30', '--bag', str(bag)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 60
    output = ''
    for line in demo.stdout:
        output += line
        if 'tracking started' in line or time.monotonic() > deadline:
            break
    time.sleep(3.0)
    # both nodes run with the bag's parameters.yaml on their command lines
    assert sorted(nodes_started_with(bag / 'parameters.yaml')) == [
        'controller_node', 'mock_baxter'], output
    demo.send_signal(signal.SIGTERM)
    rest, _ = demo.communicate(timeout=60)
    output += rest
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


def test_remapped_topics_are_recorded_and_analysed_under_their_names(tmp_path):
    config = load_config(None, {'joint_state_topic': '/baxter/joints',
                                'command_topic': '/baxter/velocity', 'duration': 1.0})
    report = simulate(config, keep_records=True)
    write_simulation_bag(tmp_path / 'bag', config, report)
    topics = {m.topic for m in read_bag(tmp_path / 'bag')}
    assert {'/baxter/joints', '/baxter/velocity'} <= topics
    assert '/robot/joint_states' not in topics
    result = analyze_bag(tmp_path / 'bag')
    assert result['samples'] == report.steps and result['commands'] == report.steps


KILLED_WRITER = """
import os, signal, sys
from baxter_constrained_ctrl.bagtools.bagio import BagWriter, joint_state
chunk_s = None if sys.argv[2] == 'none' else float(sys.argv[2])
writer = BagWriter(sys.argv[1], chunk_s=chunk_s)
for i in range(800):                               # 8 s of joint states at 100 Hz
    t = 1_700_000_000_000_000_000 + i * 10_000_000
    writer.write_message('/robot/joint_states', t, joint_state(t, ['right_s0'], [0.01 * i]))
os.kill(os.getpid(), signal.SIGKILL)               # as a killed demo: no close, no flush
"""


@pytest.mark.parametrize('chunk_s', [None, 0.5])
def test_a_killed_recording_keeps_all_but_its_last_chunk(tmp_path, chunk_s):
    bag = tmp_path / 'bag'
    run = subprocess.run([sys.executable, '-c', KILLED_WRITER, str(bag), str(chunk_s).lower()])
    assert run.returncode == -signal.SIGKILL
    read = []
    with pytest.raises(BagError, match='not closed|cut off'):
        for m in read_bag(bag):
            read.append(m.msg.position[0])
    if chunk_s is None:
        assert read == []             # rosbags' 1 MiB chunk: 8 s of a recording lost whole
    else:
        assert len(read) >= 800 - 100 * chunk_s - 1
        np.testing.assert_allclose(read, 0.01 * np.arange(len(read)))


def test_a_bag_of_small_chunks_reads_back_whole_with_rosbags_and_mcap(tmp_path):
    bag = tmp_path / 'bag'
    with BagWriter(bag, chunk_s=0.05) as writer:
        for i in range(50):
            t = 1_700_000_000_000_000_000 + i * 10_000_000
            writer.write_message('/robot/joint_states', t, joint_state(t, ['right_s0'], [i]))
    with Reader(bag) as reader:
        assert reader.message_count == 50
        assert [raw for _, _, raw in reader.messages()] and len(list(reader.messages())) == 50
    with open(next(bag.glob('*.mcap')), 'rb') as f:
        summary = make_reader(f).get_summary()
    assert summary.statistics.message_count == 50 and summary.statistics.chunk_count == 9
    np.testing.assert_allclose([m.msg.position[0] for m in read_bag(bag)], np.arange(50))


def test_replay_tells_a_halt_from_a_late_a_skipped_or_a_lost_period():
    joints = ['a', 'b']

    def period(t_s, v, late_ms=0.0, skipped=0.0):
        return 0, {'t_s': t_s, 'theta_dot_a': v, 'theta_dot_b': -v,
                   'period_lateness_ms': late_ms, 'skipped_periods': skipped}

    def commands(*pairs):
        return [(int(t * 1e9), np.array([v, -v])) for t, v in pairs]
    T = 0.002
    # the second period started 1.2 ms late: 1.6 T after the first, no zero in between
    late = [period(0.0, 0.1), period(0.0032, 0.2, late_ms=1.2)]
    data = SimpleNamespace(commands=commands((0.0, 0.1), (0.0033, 0.2)))
    assert _halts(data, late, joints, T) == set()
    # a zero command between the two: the loop halted
    data = SimpleNamespace(commands=commands((0.0, 0.1), (0.002, 0.0), (0.0042, 0.2)))
    assert _halts(data, [period(0.0, 0.1), period(0.004, 0.2)], joints, T) == {1}
    # the second command was not recorded: by the schedule, two periods missing ...
    data = SimpleNamespace(commands=commands((0.0, 0.1)))
    assert _halts(data, [period(0.0, 0.1), period(0.006, 0.2)], joints, T) == {1}
    # ... both skipped (an overrun): the first command went on acting
    assert _halts(data, [period(0.0, 0.1), period(0.006, 0.2, skipped=2.0)],
                  joints, T) == set()


def test_runs_are_found_where_the_trajectory_time_goes_back():
    ms = 1_000_000
    states = {k * 10 * ms: (None, None) for k in range(10)}        # a state every 10 ms
    # run 1 from the state at 0 (ages 0, 10, 20 ms), then lost states, run 2 from 60 ms
    metrics = [(0, {'t_s': 0.0, 'start_state_age_ms': 0.0}),
               (10 * ms, {'t_s': 0.01, 'start_state_age_ms': 10.0}),
               (20 * ms, {'t_s': 0.02, 'start_state_age_ms': 20.0}),
               (60 * ms, {'t_s': 0.0, 'start_state_age_ms': 0.0}),
               (70 * ms, {'t_s': 0.01, 'start_state_age_ms': 10.0})]
    data = RunData(states, [], [], metrics, [])
    assert run_starts(data) == [(0, 0), (60 * ms, 60 * ms)]
    # a simulation's periods all say age 0, its time only grows: one run
    simulated = [(k * 10 * ms, {'t_s': k * 0.01, 'start_state_age_ms': 0.0}) for k in range(5)]
    assert run_starts(RunData(states, [], [], simulated, [])) == [(0, 0)]
    # recorded before the start state was: the run's first period's own state
    old = [(k * 10 * ms, {'t_s': 0.02 + k * 0.01}) for k in range(3)]
    assert run_starts(RunData(states, [], [], old, [])) == [(0, 0)]
