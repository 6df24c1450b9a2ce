"""
Tasks given at run time, offline: the live `ControlLoop` against the stand-in plants.

Goals, cancels, preemptions and streamed inputs are given by a script between periods
(`simulate_plant`'s ``script``), as the node's callbacks give them; every figure is taken
from the states the arm reached (the report's records), never from the commands.
"""

from baxter_constrained_ctrl.offline.closed_loop import simulate_plant
from baxter_constrained_ctrl.params import load_config
from baxter_constrained_ctrl.runtime.control_loop import ControlLoop
from baxter_constrained_ctrl.task import GoalCode, ToolPathGoal
from helpers import THETA0
import numpy as np
import pytest

NAN3 = (np.nan, np.nan, np.nan)


def goal(times, offsets, **fields):
    """Return a relative goal through ``offsets`` [m] at ``times`` [s]."""
    return ToolPathGoal(np.array(times, float), np.array(offsets, float),
                        np.full((len(times), 3), np.nan), relative=True, **fields)


def run(script, controller='qp', plant='kinematic', duration=6.0, **overrides):
    """Run ``script(loop, t, results)`` before each period; return (records, results)."""
    config = load_config(None, {'controller': controller, 'trajectory': 'hold',
                                'duration': duration, **overrides})
    results = []

    def each(loop, t):
        script(loop, t, results)
        results.extend(loop.tasks.take_finished())
        return t < duration
    report = simulate_plant(config, plant=plant, script=each, keep_records=True)
    return report.records, results


def errors(records):
    """Return the times [s] and ``|p_d - p|`` [m] of the records (states reached)."""
    return (np.array([r.t for r in records]),
            np.array([np.linalg.norm(r.p_d - r.p) for r in records]))


def at(time_s):
    """Return a script that calls ``action(loop, t)`` once, at ``time_s``."""
    def once(action):
        done = []

        def script(loop, t, results):
            if not done and t >= time_s:
                done.append(action(loop, t))
        script.done = done
        return script
    return once


@pytest.mark.parametrize('plant', ['kinematic', 'dynamic'])
@pytest.mark.parametrize('controller', ['qp', 'closed_form'])
def test_a_goal_ends_successful_and_settles_within_the_goal_tolerance(controller, plant):
    path = goal([1.0, 2.0], [[0, -0.01, 0.005], [0, -0.02, 0.0]])
    script = at(0.2)(lambda loop, t: loop.follow('a', path, t))
    records, results = run(script, controller, plant, duration=4.2)
    assert script.done == [None]
    assert [r.code for r in results] == [GoalCode.SUCCESSFUL]
    t, e = errors(records)
    end = 0.2 + 2.0
    assert e[t > end + 1.0].max() <= 1e-4            # within 1 s of the path's end, and after
    assert results[0].statistics.max_error_m >= e[(t > 0.3) & (t < end)].max() * 0.5


@pytest.mark.parametrize('plant', ['kinematic', 'dynamic'])
@pytest.mark.parametrize('controller', ['qp', 'closed_form'])
def test_a_streamed_target_is_reached_and_held_within_the_goal_tolerance(controller, plant):
    state = {}

    def script(loop, t, results):
        if 'start' not in state and t >= 0.2:
            state['start'] = loop.start_servo(t)
            state['p0'] = loop.trajectory.sample(loop.task_time_s(t)).position_m
        if 'p0' in state and t < 1.5:                 # a stream of one target, then none
            loop.servo_input(t, target_m=state['p0'] + [0.0, -0.02, 0.0])
    records, _ = run(script, controller, plant, duration=4.0,
                     servo_max_speed=0.05)
    assert state['start'] == ''
    t, e = errors(records)
    speeds = np.linalg.norm(np.diff([r.p_d for r in records], axis=0), axis=1) / np.diff(t)
    assert speeds.max() <= 0.05 * 1.001                 # the desired point, never faster
    # the tool too: its commanded speed is capped in servo mode (cap_tool_speed), over
    # the whole period; the dynamic arm lags it
    tool = np.linalg.norm(np.diff([r.p for r in records], axis=0), axis=1) / np.diff(t)
    print(f'{controller} {plant}: tool speed / servo_max_speed {tool.max() / 0.05:.4f}')
    assert tool.max() <= 0.05 * 1.001
    assert e[t > 3.0].max() <= 1e-4
    assert np.linalg.norm(records[-1].p - (state['p0'] + [0.0, -0.02, 0.0])) <= 1e-4


@pytest.mark.parametrize('controller', ['qp', 'closed_form'])
def test_cancel_comes_to_rest_within_stop_time_along_the_path_and_holds(controller):
    path = goal([3.0], [[0, -0.03, 0.0]])
    state = {}

    def script(loop, t, results):
        if 'sent' not in state and t >= 0.2:
            state['sent'] = loop.follow('a', path, t)
        if 'cancel' not in state and t >= 1.5:
            state['cancel'] = (t, loop.cancel('a', t))
    records, results = run(script, controller, 'kinematic', duration=3.0)
    canceled, accepted = state['cancel']
    assert accepted and [r.code for r in results] == [GoalCode.STOPPED]
    assert results[0].message == 'canceled'
    t = np.array([r.t for r in records])
    p, p_d = np.array([r.p for r in records]), np.array([r.p_d for r in records])
    rest = t > canceled + 0.5 + 0.02                     # stop_time + 2 periods
    assert np.ptp(p_d[rest], axis=0).max() == 0.0        # the desired point holds
    tool_speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(t)
    # the tool comes to rest with the desired point (the QP's band narrows rest_lookahead
    # before it), and within the goal tolerance of it
    assert tool_speed[rest[1:]].max() < 1e-3                  # < 1 mm/s
    assert tool_speed[t[1:] > canceled + 1.0].max() < 1e-4
    assert np.linalg.norm(p[-1] - p_d[-1]) <= 1e-4
    commands = np.array([r.theta_dot for r in records])
    assert np.abs(np.diff(commands, axis=0)).max() <= 10.0 * 0.01 + 1e-9


def test_a_second_goal_and_a_streamed_target_preempt_without_a_jump():
    first, second = goal([3.0], [[0, -0.03, 0.0]]), goal([2.0], [[0, 0.0, 0.01]])
    state = {}

    def script(loop, t, results):
        if 'a' not in state and t >= 0.2:
            state['a'] = loop.follow('a', first, t)
        if 'b' not in state and t >= 1.2:
            state['b'] = loop.follow('b', second, t)
        if 'servo' not in state and t >= 2.0:
            state['servo'] = loop.servo_input(t, velocity_m_s=np.array([0.0, 0.01, 0.0]))
    records, results = run(script, 'qp', 'kinematic', duration=3.0, servo_autostart=True)
    assert [(r.goal_id, r.code) for r in results] == [
        ('a', GoalCode.ABORTED), ('b', GoalCode.ABORTED)]
    assert 'preempted by goal b' in results[0].message
    assert 'preempted by servoing' in results[1].message
    p_d = np.array([r.p_d for r in records])
    steps = np.linalg.norm(np.diff(p_d, axis=0), axis=1)
    assert steps.max() < 0.05 * 0.01 * 2                # no jump of the desired point
    commands = np.array([r.theta_dot for r in records])
    assert np.abs(np.diff(commands, axis=0)).max() <= 10.0 * 0.01 + 1e-9


def test_a_path_tolerance_too_tight_aborts_the_goal_and_holds():
    path = goal([2.0], [[0, -0.02, 0.0]], path_tolerance_m=1e-6)
    script = at(0.2)(lambda loop, t: loop.follow('a', path, t))
    _, results = run(script, 'qp', 'kinematic', duration=2.0)
    assert [r.code for r in results] == [GoalCode.PATH_TOLERANCE_VIOLATED]
    assert 'beyond the path tolerance 0.001 mm' in results[0].message


def test_start_is_explicit_refused_over_the_trajectory_and_preempts_a_goal():
    config = load_config(None, {'controller': 'closed_form', 'autostart': False})
    loop = ControlLoop(config)
    for k in range(3):
        loop.on_joint_state(loop.joints, THETA0, int(k * 1e7), k * 0.01)
        loop.step(k * 0.01)
    assert loop.start(0.02) == ''
    assert 'the built-in trajectory is running' in loop.start(0.03)
    loop.stop()
    assert loop.follow('a', goal([1.0], [[0, -0.01, 0.0]]), 0.03) is None
    assert loop.start(0.03) == ''                     # preempts the goal
    (result,) = loop.tasks.take_finished()
    assert result.code is GoalCode.ABORTED and '~/start' in result.message


def test_a_goal_pauses_with_stale_input_and_resumes_on_its_path_to_success():
    loop = ControlLoop(load_config(None, {'controller': 'closed_form', 'autostart': False}))
    q, T = np.array(THETA0, dtype=float), 0.01
    path = goal([2.0], [[0, -0.01, 0.0]])
    modes, results = [], []
    for k in range(500):
        now = k * T
        if not 100 <= k < 130:                            # 0.3 s without joint states
            loop.on_joint_state(loop.joints, q, int(round(now * 1e9)), now)
        if k == 10:
            assert loop.follow('a', path, now) is None
        out = loop.step(now)
        q = q + out.theta_dot * T                        # the arm executes the command
        modes.append(str(out.mode))
        results.extend(loop.tasks.take_finished())
    assert 'paused' in modes[100:131] and modes[140] == 'tracking'
    assert [r.code for r in results] == [GoalCode.SUCCESSFUL]
    assert loop.supervisor.paused_total_s > 0.2        # its clock stood still meanwhile
