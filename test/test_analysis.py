"""
bagtools/analysis.py: a recorded run recomputed from its joint states.

On simulated bags (their figures known), the sample bags (against Pinocchio read
independently), bags rewritten the ways real recordings differ, and damaged ones: what
can be read is analysed and what is missing is said.
"""

import json
from pathlib import Path
import shutil

from baxter_constrained_ctrl import cli
from baxter_constrained_ctrl.bagtools.analysis import (_command_velocities, analyze_bag,
                                                       run_config, run_starts, RunData)
from baxter_constrained_ctrl.bagtools.bagio import (BagWriter, float64_array, joint_state,
                                                    point_stamped, read_bag, TYPESTORE)
from baxter_constrained_ctrl.bagtools.recording import write_parameters, write_simulation_bag
from baxter_constrained_ctrl.bagtools.replay import replay_bag
from baxter_constrained_ctrl.errors import BagError
from baxter_constrained_ctrl.interface import TOPIC_TYPES
from baxter_constrained_ctrl.model.kinematics import ARM_JOINTS
from baxter_constrained_ctrl.offline.simulation import simulate
from baxter_constrained_ctrl.params import load_config
from helpers import BAGS, cli_refuses, damaged_sample, default_config
import numpy as np
from pin_reference import Reference
import pytest
from ros_probe import ARM
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores

SAMPLES = ['demo_qp', 'demo_closed_form']
JOINTS = list(default_config().joints)
COMMANDS = '/right_arm_velocity_controller/commands'


# --- simulated bags: the figures of the simulation -------------------------------------------

def test_a_simulated_bag_analyses_like_the_simulation(simulated_qp_run):
    report, bag = simulated_qp_run
    result = analyze_bag(bag)
    assert result['W_M'] == pytest.approx(report.W_M, rel=1e-12)
    assert result['W_C'] == pytest.approx(report.W_C, rel=1e-12)
    assert result['max_abs_error_mm'] == pytest.approx(report.max_abs_error_mm, rel=1e-9)
    assert result['complete'] and result['disagreement']['tool_position_mm'] == 0.0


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


# --- the sample bags: stored figures, and Pinocchio from the recorded states ----------------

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


# --- bags as recorded: other command types, lost and shifted samples, no metadata -----------

def rewrite(source, target, change=None, topics=None, parameters=True):
    """Copy a bag message by message through ``change(topic, msg, t) -> records``."""
    with BagWriter(target, {**TOPIC_TYPES, **(topics or {})}) as writer:
        for topic, msg, t in read_bag(source):
            for topic_, msg_, t_ in (change(topic, msg, t) if change else [(topic, msg, t)]):
                writer.write_message(topic_, t_, msg_)
    if parameters:
        for name in ('parameters.yaml', 'bag_info.yaml'):
            if (Path(source) / name).is_file():
                shutil.copy(Path(source) / name, Path(target) / name)
    return target


def test_commands_recorded_as_joint_states_are_read(simulated_bag, tmp_path):
    def as_joint_state(topic, msg, t):
        if topic == COMMANDS:
            return [(topic, joint_state(t, JOINTS[::-1], velocity=list(msg.data)[::-1]), t)]
        return [(topic, msg, t)]
    bag = rewrite(simulated_bag, tmp_path / 'js', as_joint_state,
                  {COMMANDS: 'sensor_msgs/msg/JointState'})
    expected, result = analyze_bag(simulated_bag), analyze_bag(bag)
    assert result['commands'] == expected['commands'] == 50
    assert result['command_rate_hz'] == pytest.approx(expected['command_rate_hz'])
    assert result['speed_limit_violations'] == expected['speed_limit_violations']


def test_analysis_reads_velocity_mode_joint_commands_by_name():
    names = list(reversed(ARM_JOINTS))
    msg = TYPESTORE.types['baxter_core_msgs/msg/JointCommand'](
        mode=2, command=np.arange(7.0)[::-1].copy(), names=names)
    np.testing.assert_array_equal(_command_velocities(msg, list(ARM_JOINTS)), np.arange(7.0))
    msg.mode = 1                                  # position mode: not velocities
    assert _command_velocities(msg, list(ARM_JOINTS)) is None


def test_an_isolated_nan_joint_state_is_skipped_and_counted(simulated_bag, tmp_path, capsys):
    seen = []

    def one_nan(topic, msg, t):
        if topic == '/robot/joint_states':
            seen.append(t)
            if len(seen) == 20:
                msg = joint_state(t, msg.name, [float('nan')] * len(msg.name), msg.velocity)
        return [(topic, msg, t)]
    bag = rewrite(simulated_bag, tmp_path / 'nan', one_nan)
    result = analyze_bag(bag)
    assert result['skipped']['joint_states_not_finite'] == 1
    assert result['samples'] == 49 and result['max_abs_error_mm'] is not None
    assert cli.main(['analyze', str(bag)]) == 0
    assert '1 joint states not finite' in capsys.readouterr().out


def test_tool_positions_match_joint_states_within_a_tolerance(simulated_bag, tmp_path, capsys):
    last = []

    def shifted(topic, msg, t):
        if topic == '/controller_node/tool_position':
            stamp = msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec
            last[:] = [msg]
            return [(topic, point_stamped(stamp + 1, [msg.point.x, msg.point.y, msg.point.z]),
                     t)]
        return [(topic, msg, t)]
    bag = tmp_path / 'shifted'
    with BagWriter(bag) as writer:
        for record in read_bag(simulated_bag):
            for topic, msg, t in shifted(*record):
                writer.write_message(topic, t, msg)
        # one more period whose tool position is outside the joint-state window
        t_after = t + 10 ** 9
        writer.write_message('/controller_node/desired_tool_position', t_after,
                             point_stamped(t_after, [0.8, 0.0, 0.0]))
        writer.write_message('/controller_node/tool_position', t_after,
                             point_stamped(t_after, [0.8, 0.0, 0.0]))
    shutil.copy(simulated_bag / 'parameters.yaml', bag / 'parameters.yaml')
    expected, result = analyze_bag(simulated_bag), analyze_bag(bag)
    assert result['max_abs_error_mm'] == pytest.approx(expected['max_abs_error_mm'])
    assert result['samples'] == expected['samples']
    assert result['skipped'] == {'tool_positions_without_a_joint_state': 1}
    assert cli.main(['analyze', str(bag)]) == 0
    assert '1 tool positions without a joint state' in capsys.readouterr().out


def test_a_complete_bag_without_metadata_is_read_and_replayed(simulated_bag, tmp_path, capsys):
    bag = tmp_path / 'nometa'
    shutil.copytree(simulated_bag, bag)
    (bag / 'metadata.yaml').unlink()
    assert analyze_bag(bag)['complete'] is True
    replayed = replay_bag(bag)
    assert replayed['complete'] is True and replayed['periods'] == 50
    assert cli.main(['analyze', str(bag)]) == 0
    out = capsys.readouterr()
    assert 'not closed' not in out.out + out.err


def test_a_bag_without_parameters_needs_config(simulated_bag, tmp_path, capsys):
    bag = rewrite(simulated_bag, tmp_path / 'noparams', parameters=False)
    cli_refuses(capsys, ['analyze', str(bag)], f'{bag} has no parameters.yaml (the settings '
                'of the run); give them with --config FILE')
    cli_refuses(capsys, ['replay', str(bag)], 'has no parameters.yaml')
    config = tmp_path / 'run.yaml'
    write_parameters(tmp_path, default_config(duration=0.5, controller='closed_form'))
    (tmp_path / 'parameters.yaml').rename(config)
    assert cli.main(['analyze', str(bag), '--config', str(config)]) == 0


def test_a_foreign_bag_names_the_topic_and_joints_looked_for(tmp_path, capsys):
    bag = tmp_path / 'foreign'
    with BagWriter(bag) as writer:
        for i in range(5):
            t = 1_700_000_000_000_000_000 + i * 10_000_000
            writer.write_message('/robot/joint_states', t, joint_state(t, ['a', 'b'], [0, 1]))
    write_parameters(bag, default_config())
    cli_refuses(capsys, ['analyze', str(bag)], 'no joint states of the arm were recorded: '
                'looked for sensor_msgs/JointState on /robot/joint_states with the joints '
                f'{", ".join(JOINTS)}; the recording holds /robot/joint_states (5)')


# --- damaged bags: analysed as far as they read ----------------------------------------------

def test_a_bag_cut_off_in_its_first_chunk_gives_a_clear_error(tmp_path, capsys):
    bag = damaged_sample(tmp_path, keep=0.01)      # less than half a second
    with pytest.raises(BagError, match='cut off or corrupt'):
        analyze_bag(bag)
    cli_refuses(capsys, ['analyze', str(bag)], 'cut off or corrupt')


def test_a_bag_cut_off_at_half_is_analysed_up_to_the_cut(tmp_path):
    # the demo writes half-second chunks: what was recorded before the cut is kept
    result = analyze_bag(damaged_sample(tmp_path, keep=0.5))
    assert result['complete'] is False and 'cut off or corrupt' in result['read_error']
    assert 300 < result['samples'] < 500               # of 801 joint states


def test_analyze_exits_non_zero_on_an_incomplete_bag(tmp_path, capsys):
    assert cli.main(['analyze', str(damaged_sample(tmp_path))]) == 1
    assert 'WARNING: bag incomplete, analysed what could be read' in capsys.readouterr().out


def test_corrupt_bag_is_analysed_as_far_as_it_reads(tmp_path):
    result = analyze_bag(damaged_sample(tmp_path, 'corrupt'))
    assert result['complete'] is False and 'read_error' in result
    assert result['samples'] > 100


def test_not_a_bag_is_refused(tmp_path):
    with pytest.raises(BagError, match='not a directory'):
        analyze_bag(tmp_path / 'missing')
    with pytest.raises(BagError, match='no .mcap file'):
        analyze_bag(tmp_path)


# --- runs within a recording ------------------------------------------------------------------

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


# --- what the arm was sent: every command checked -----------------------------------------

@pytest.mark.parametrize('what, replace, key', [
    ('all NaN', lambda k, data: np.full(7, np.nan), 'non_finite_commands'),
    ('10 rad/s', lambda k, data: np.full(7, 10.0), 'speed_limit_violations'),
    ('a step of 0.5 rad/s', lambda k, data: data + (0.5 if k == 25 else 0.0),
     'acceleration_violations'),
])
def test_commands_that_break_a_rule_are_counted_and_fail_the_run(
        simulated_bag, tmp_path, capsys, what, replace, key):
    count = [0]

    def change(topic, msg, t):
        if topic == COMMANDS:
            count[0] += 1
            msg = float64_array(replace(count[0], np.asarray(msg.data, float)))
        return [(topic, msg, t)]
    bag = rewrite(simulated_bag, tmp_path / 'bad', change)
    result = analyze_bag(bag)
    assert result[key] >= 1 and result['failed'], (what, result[key])
    assert analyze_bag(simulated_bag)[key] == 0 and not analyze_bag(simulated_bag)['failed']
    assert cli.main(['analyze', str(bag)]) == 1
    assert 'FAILED: ' in capsys.readouterr().out


def test_a_bag_of_the_current_format_is_read_as_recorded_an_old_one_as_it_ran(
        simulated_bag, tmp_path):
    assert (simulated_bag / 'bag_info.yaml').read_text() == 'format_version: 2\n'
    assert run_config(simulated_bag).max_joint_acceleration == 10.0
    old = rewrite(simulated_bag, tmp_path / 'old')          # then made a format-1 bag
    (old / 'bag_info.yaml').unlink()
    text = (old / 'parameters.yaml').read_text()
    (old / 'parameters.yaml').write_text('\n'.join(
        line for line in text.splitlines() if 'max_joint_acceleration' not in line) + '\n')
    assert run_config(old).max_joint_acceleration == 0.0       # it ran without the limit
    (old / 'bag_info.yaml').write_text('format_version: 2\n')
    assert run_config(old).max_joint_acceleration == 10.0      # a missing key: the default
    assert run_config(simulated_bag).rest_speed == 0.002
    (old / 'parameters.yaml').write_text('\n'.join(
        line for line in text.splitlines() if 'rest_speed' not in line) + '\n')
    assert run_config(old).rest_speed == 0.0       # added after format 2: it ran without it
    (old / 'bag_info.yaml').write_text('format_version: two\n')
    with pytest.raises(BagError, match='expected format_version: <a whole number>'):
        run_config(old)
