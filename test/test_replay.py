"""
bagtools/replay.py: a recording's commands recomputed offline from its own joint states.

A simulated bag and the sample bags replay to what they recorded; a damaged bag replays
what can be read and says so; halts are told apart from late, skipped and lost periods.
"""

from types import SimpleNamespace

from baxter_constrained_ctrl import cli
from baxter_constrained_ctrl.bagtools.analysis import (analyze_bag, collect, read_records,
                                                       run_config)
from baxter_constrained_ctrl.bagtools.replay import _halts, replay_bag, replay_run
from baxter_constrained_ctrl.errors import BagError
from helpers import BAGS, damaged_sample
import numpy as np
import pytest

SAMPLES = ['demo_qp', 'demo_closed_form']


def test_a_simulated_bag_replays_exactly_and_alpha_matters(simulated_qp_run):
    _, bag = simulated_qp_run
    assert replay_bag(bag)['max_abs_difference_rad_s'] == 0.0
    other = replay_bag(bag, overrides={'alpha': 1.0})
    assert other['max_abs_difference_rad_s'] > 1e-3            # alpha matters


def test_a_run_that_followed_streamed_inputs_is_refused_with_the_reason(simulated_qp_run):
    # the recorder keeps ~/tool_target and ~/tool_velocity; their run has no built-in path
    _, bag = simulated_qp_run
    records, _ = read_records(bag)
    config = run_config(bag)
    streamed = ('/controller_node/tool_velocity', SimpleNamespace(), records[-1][2])
    data = collect([*records, streamed], list(config.joints), config.joint_state_topic,
                   config.resolved_command_topic)
    with pytest.raises(BagError, match=r'streamed inputs \(1 on /controller_node/'
                       r'tool_velocity\): replay rebuilds the built-in trajectory only'):
        replay_run(data, config)


@pytest.mark.parametrize('name', SAMPLES)
def test_replaying_a_sample_bag_with_its_own_settings_reproduces_its_commands(name):
    result = replay_bag(BAGS / name)
    assert result['periods'] >= 700
    assert result['max_abs_difference_rad_s'] <= 1e-9
    assert result['max_abs_recorded_rad_s'] > 0.01


@pytest.mark.parametrize('metadata', [True, False])
def test_replay_reads_what_analyze_reads_and_says_what_is_missing(tmp_path, capsys, metadata):
    bag = damaged_sample(tmp_path, metadata=metadata)
    analysed = analyze_bag(bag)
    result = replay_bag(bag)
    assert analysed['complete'] is False and result['complete'] is False
    assert result['periods'] > 100
    assert 'cut off or corrupt' in result['read_error']
    assert cli.main(['replay', str(bag)]) == 1
    assert 'WARNING: bag incomplete, replayed what could be read' in capsys.readouterr().out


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


def test_a_bag_whose_commands_are_not_what_the_metrics_say_fails_the_replay(
        simulated_qp_run, tmp_path, capsys):
    # the command messages replaced by 10 rad/s: the metrics still say what was computed
    from baxter_constrained_ctrl.bagtools.bagio import float64_array
    from test_analysis import COMMANDS, rewrite
    _, source = simulated_qp_run

    def replaced(topic, msg, t):
        if topic == COMMANDS:
            msg = float64_array(np.full(7, 10.0))
        return [(topic, msg, t)]
    bag = rewrite(source, tmp_path / 'replaced', replaced)
    result = replay_bag(bag)
    assert result['commands_not_recorded'] == result['periods'] > 0
    assert replay_bag(source)['commands_not_recorded'] == 0
    assert cli.main(['replay', str(bag)]) == 1
    assert 'not among the recorded command messages' in capsys.readouterr().out
