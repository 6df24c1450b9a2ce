"""
The demo as users run it: mock_baxter and controller_node as separate processes over DDS.

10 s of the paper trajectory, recorded into a rosbag2 MCAP bag, then checked from the bag:
the tracking error, the constraint velocity recomputed from the recorded joint states,
the limits, and the last command being zero after the controller is stopped.
"""

import os
import signal
import threading
import time

from baxter_constrained_ctrl.bagtools.bagio import read_bag
from baxter_constrained_ctrl.bagtools.replay import replay_bag
from baxter_constrained_ctrl.nodes.demo import run_demo
from mcap.reader import make_reader
import numpy as np
import pytest


@pytest.fixture(scope='module')
def demo_run(tmp_path_factory):
    bag = tmp_path_factory.mktemp('e2e') / 'bag'
    # qp_time_limit 0: the live QP's wall-clock budget would turn a preemption of this
    # loaded machine into a fallback, and this run checks the QP itself (the budget has
    # its own test in test_qp.py)
    return run_demo(None, 10.0, str(bag), {'qp_time_limit': 0.0}, log=lambda *_: None), bag


def test_tracks_the_paper_trajectory_over_dds(demo_run):
    result, _ = demo_run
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
    assert result['fallbacks'] == 0
    assert result['command_rate_hz'] == pytest.approx(100.0, rel=0.05)
    assert result['disagreement']['tool_position_mm'] < 1e-9


def test_the_bag_is_readable_by_mcap_and_ends_with_a_zero_command(demo_run):
    _, bag = demo_run
    files = list(bag.glob('*.mcap'))
    assert len(files) == 1
    with open(files[0], 'rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {c.topic for c in summary.channels.values()}
        assert '/robot/joint_states' in topics and '/diagnostics' in topics
        assert summary.statistics.message_count > 1000
        assert {s.encoding for s in summary.schemas.values()} == {'ros2msg'}
    commands = [m.msg for m in read_bag(bag, ['/right_arm_velocity_controller/commands'])]
    assert np.abs(commands[len(commands) // 2].data).max() > 0
    np.testing.assert_array_equal(commands[-1].data, 0.0)


def test_the_demo_starts_again_after_the_joint_states_stopped(tmp_path):
    # the mock frozen for 0.4 s, 2 s into tracking (as when this machine stalls): the
    # controller stops on stale input and waits; the demo, as operator, starts it again
    pids, freezes = [], []

    def freeze():
        os.kill(pids[0], signal.SIGSTOP)
        time.sleep(0.4)
        os.kill(pids[0], signal.SIGCONT)

    def log(text):
        if 'started (pids ' in text:                     # mock_baxter first
            pids.extend(int(p) for p in text.split('(pids ')[1].split(')')[0].split(', '))
        if text.startswith('demo: tracking started') and not freezes:
            freezes.append(threading.Timer(2.0, freeze))
            freezes[0].start()
    result = run_demo(None, 5.0, str(tmp_path / 'bag'), {'qp_time_limit': 0.0}, log=log)
    freezes[0].join()
    # (a stall of this machine's own may have added a restart)
    assert result['restarts'] >= 1 and result['runs'] == result['restarts'] + 1
    assert result['duration_s'] >= 5.0
    assert result['max_constraint_error_mm'] <= 0.2
    assert result['joint_limit_violations'] == 0 and result['speed_limit_violations'] == 0
    # replay takes the first run only, and says so: replayed against the first run's
    # path and plane, the second would differ by the whole command
    replay = replay_bag(tmp_path / 'bag')
    assert replay['runs'] == result['runs'] and replay['runs_replayed'] == 1
    assert replay['max_abs_difference_rad_s'] < 1e-6 < replay['max_abs_recorded_rad_s']
