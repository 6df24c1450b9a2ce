"""
`ControlLoop` without ROS: modes, starts, faults, the halt rule, the bounds, under faults.

The loop against a `MockArm` on a simulated clock (a trajectory into a joint limit, a
pose near a singularity, an OSQP out of iterations, hypothesis over random poses and
figure-8s) never sends an unsafe command; those tests record a row of doc/reliability.md's
reliability table each (`campaign` fixture).
"""

from baxter_constrained_ctrl.controllers.osqp_solver import Solution
from baxter_constrained_ctrl.errors import SingularConfiguration
from baxter_constrained_ctrl.factory import build_constrained_arm, build_controller, \
    build_trajectory
from baxter_constrained_ctrl.model.kinematics import ArmModel
from baxter_constrained_ctrl.offline.closed_loop import PlantTiming, simulate_plant
from baxter_constrained_ctrl.params import load_config
from baxter_constrained_ctrl.report import fallback_switches
from baxter_constrained_ctrl.resources import config_path
from baxter_constrained_ctrl.runtime.control_loop import ControlLoop, FaultName, Mode
from baxter_constrained_ctrl.runtime.mock_arm import MockArm
from baxter_constrained_ctrl.runtime.prediction import CommandHistory, predict
from baxter_constrained_ctrl.task import GoalCode, ToolPathGoal
from helpers import THETA0
from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
import pytest
from ros_probe import ARM

PERIOD = 0.01


@pytest.fixture(scope='module')
def loop_factory():
    loops = {}

    def make(**overrides):
        key = tuple(sorted(overrides.items()))
        if key not in loops:
            loops[key] = load_config(None, {'controller': 'closed_form', **overrides})
        return ControlLoop(loops[key])
    return make


def feed(loop, q, start_s, periods):
    """Give the loop a fresh joint state and run a period, ``periods`` times."""
    outputs = []
    for i in range(periods):
        now = start_s + i * PERIOD
        loop.on_joint_state(loop.joints, q, int(now * 1e9), now)
        outputs.append(loop.step(now))
    return outputs


def test_autostart_at_a_singular_pose_reports_why_it_cannot_start(loop_factory):
    loop = loop_factory(autostart=True)
    singular = np.zeros(7)             # arm straight: J_er's smallest singular value 2.5e-4 m
    out = feed(loop, singular, 0.0, 3)
    assert loop.mode is Mode.IDLE
    names = [f.name for f in out[-1].faults]
    assert FaultName.START_FAILED in names
    assert 'cannot start: smallest singular value of J_C / J_er' in \
        out[-1].faults[names.index(FaultName.START_FAILED)].message
    assert np.all(out[-1].theta_dot == 0.0)


def test_after_stop_stale_input_does_not_restart_tracking(loop_factory):
    loop = loop_factory(autostart=True)
    feed(loop, THETA0, 0.0, 3)
    assert loop.mode is Mode.TRACKING
    loop.stop()
    loop.step(1.0)                                      # stale: no joint state for 1 s
    out = feed(loop, THETA0, 2.0, 5)                    # input is back
    assert loop.mode is Mode.IDLE and np.all(out[-1].theta_dot == 0.0)
    assert loop.start(2.05) == ''                       # only ~/start starts again
    assert loop.mode is Mode.TRACKING


def test_stale_input_pauses_the_task_and_fresh_input_resumes_it_on_the_same_path(
        loop_factory):
    loop = loop_factory(autostart=True)
    feed(loop, THETA0, 0.0, 3)
    out = loop.step(0.5)                                # no joint state for 0.48 s
    assert FaultName.STALE_INPUT in [f.name for f in out.faults] and loop.mode is Mode.PAUSED
    assert np.all(out.theta_dot == 0.0)
    paused_at = loop.task_time_s(0.5)
    assert loop.task_time_s(0.9) == paused_at           # the task's clock stands still
    out = feed(loop, THETA0, 0.9, 2)                    # back within resume_timeout
    assert loop.mode is Mode.TRACKING and not out[-1].faults
    np.testing.assert_array_equal(loop.start_pose_rad, THETA0)   # the same run
    assert out[0].metrics['t_s'] == pytest.approx(paused_at)     # on from where it stood
    assert out[0].metrics['paused_s'] == pytest.approx(0.9 - 0.5)


def test_a_pause_longer_than_resume_timeout_halts_until_start(loop_factory):
    loop = loop_factory(autostart=True, resume_timeout=0.5)
    feed(loop, THETA0, 0.0, 3)
    loop.step(0.2)
    out = feed(loop, THETA0, 1.0, 3)                    # back 0.8 s after the pause
    assert loop.mode is Mode.IDLE and np.all(out[-1].theta_dot == 0.0)
    held = [f for f in out[-1].faults if f.name == FaultName.STALE_INPUT]
    assert held and 'resume_timeout' in held[0].message and '~/start' in held[0].message
    assert loop.start(1.03) == ''                       # a new run, from the pose now
    out = feed(loop, THETA0, 1.04, 2)
    assert loop.mode is Mode.TRACKING and not out[-1].faults
    assert out[-1].metrics['t_s'] < 0.05                # from its beginning, asked for


def test_a_paused_task_does_not_resume_where_the_arm_was_moved_away(loop_factory):
    loop = loop_factory(autostart=True)
    feed(loop, THETA0, 0.0, 3)
    loop.step(0.3)
    moved = np.array(THETA0) + 0.05                     # ~5 cm of tool motion
    out = feed(loop, moved, 0.5, 2)
    assert loop.mode is Mode.IDLE and np.all(out[-1].theta_dot == 0.0)
    reason = ' '.join(f.message for f in out[-1].faults)
    assert 'cannot resume: the tool is' in reason and 'path_tolerance 5 mm' in reason
    np.testing.assert_array_equal(loop.start_pose_rad, THETA0)   # no restart by itself


def test_after_an_e_stop_only_start_resumes_whatever_autostart_says(loop_factory):
    loop = loop_factory(autostart=True)
    feed(loop, THETA0, 0.0, 3)
    loop.step(0.33)                                     # joint states stop: paused
    loop.set_robot_ready(False, 'e-stop pressed')
    feed(loop, THETA0, 0.4, 3)                          # states back, robot e-stopped
    loop.set_robot_ready(True)                          # released and enabled again
    out = feed(loop, THETA0, 0.5, 20)
    assert loop.mode is Mode.IDLE
    assert all(np.all(o.theta_dot == 0.0) for o in out)
    assert loop.start(0.7) == '' and loop.mode is Mode.TRACKING


def test_interleaved_invalid_states_stop_the_task_clock_no_catch_up(loop_factory):
    loop = loop_factory(autostart=True, trajectory='hold')   # the arm here does not move
    feed(loop, THETA0, 0.0, 3)
    tracked = 0
    for i in range(3, 300):                             # 3 s, every other state invalid
        now = i * PERIOD
        if i % 2:
            loop.on_joint_state(loop.joints, [np.nan] * 7, int(now * 1e9), now)
        else:
            loop.on_joint_state(loop.joints, THETA0, int(now * 1e9), now)
        tracked += bool(loop.step(now).metrics)
    out = feed(loop, THETA0, 3.0, 1)[-1]
    assert loop.mode is Mode.TRACKING
    # the path advanced only in the periods that tracked, never during the halts
    assert out.metrics['t_s'] == pytest.approx((3 + tracked) * PERIOD, abs=1e-9)


def test_switching_controller_while_tracking_keeps_tracking(loop_factory):
    loop = loop_factory(autostart=True)
    feed(loop, THETA0, 0.0, 3)
    loop.update(controller='qp')
    out = feed(loop, THETA0, 0.03, 3)[-1]
    assert loop.controller_name == 'qp' and loop.mode is Mode.TRACKING
    assert np.abs(out.theta_dot).max() > 0.0 and not out.faults


def test_the_prediction_moves_the_state_on_by_what_was_commanded_and_clamps():
    model = ArmModel()
    q = np.array(THETA0)
    v = np.array([1.0, 0, 0, 0, 0, 0, 0])
    history = CommandHistory(7, 8)
    assert history.displacement(0.0, 1.0) is None            # nothing commanded: at rest
    history.record(1.0, v)
    np.testing.assert_allclose(predict(q, history.displacement(0.995, 1.005), model),
                               q + 0.005 * v)                 # half of it before 1.0: rest
    assert predict(q, None, model) is q
    far = predict(q, history.displacement(1.0, 11.0), model)
    assert far[0] == model.upper_limits_rad[0]


def test_a_state_older_than_a_period_is_moved_on_by_each_command_that_acted():
    # FORMULATION 11's theta_dot_last (t_now - t_m) where only the last command acted; for
    # an older state, every command over its own interval (here 5 periods of 2 ms)
    history = CommandHistory(2, 4)           # fewer slots than commands: the oldest go
    for k in range(6):
        history.record(0.002 * k, np.array([float(k), 1.0]))
    assert history.displacement(0.0105, 0.0105) is None        # an empty interval
    # from 5 ms: k=2 over 1 ms, k=3, 4 over 2 ms each, k=5 from 10 to 11 ms
    np.testing.assert_allclose(history.displacement(0.005, 0.011),
                               [2 * 0.001 + 3 * 0.002 + 4 * 0.002 + 5 * 0.001, 0.006])
    np.testing.assert_allclose(history.displacement(0.0105, 0.011), [5 * 0.0005, 0.0005])
    history.record(0.012, None)               # halted: at rest from then on
    np.testing.assert_allclose(history.displacement(0.011, 0.02), [5 * 0.001, 0.001])


def test_at_500_hz_on_100_hz_joint_states_the_qp_tracks_within_the_bound():
    # moving a 10 ms old state on by the last command alone gave 3.6 mm and 177
    # fallbacks in 20 s; what the arm reached is judged (plant metrics)
    config = load_config(None, {'rate_hz': 500.0, 'duration': 6.0})
    report = simulate_plant(config, 'qp', 'kinematic', PlantTiming(publish_rate_hz=100.0))
    assert report.fallbacks == 0
    assert report.max_abs_error_after_settle_mm < 1.1       # delta = 1 mm, plus rounding
    assert report.max_constraint_error_mm < 0.01


def test_no_command_changes_by_more_than_a_t_through_run_time_changes(loop_factory):
    # alpha, the controller and delta changed while tracking: each stepped the command
    # by 0.18-1 rad/s in one period without the limit (4 rad/s^2: 0.04 rad/s a period)
    loop = loop_factory(controller='qp', autostart=True, max_joint_acceleration=4.0)
    q, previous, largest = np.array(THETA0), None, 0.0
    changes = {100: {'alpha': 0.0}, 150: {'controller': 'closed_form'},
               200: {'controller': 'qp'}, 250: {'delta': 0.1}, 300: {'delta': 0.0001}}
    for i in range(400):
        now = i * PERIOD
        if i in changes:
            loop.update(**changes[i])
        loop.on_joint_state(loop.joints, q, int(now * 1e9), now)
        out = loop.step(now)
        assert loop.mode is Mode.TRACKING or i == 0
        if previous is not None:
            largest = max(largest, float(np.abs(out.theta_dot - previous).max()))
        previous = out.theta_dot
        q = q + out.theta_dot * PERIOD
    assert largest <= 4.0 * PERIOD * (1 + 1e-6)
    assert largest > 0.9 * 4.0 * PERIOD                 # the limit was what held it


def test_a_stamp_far_from_the_clock_is_refused_and_never_locks_the_gate(loop_factory):
    loop = loop_factory(autostart=True)
    feed(loop, THETA0, 0.0, 3)
    fault = loop.on_joint_state(loop.joints, THETA0, int(2.1e18), 0.03, 2.1e9)   # in 2036
    assert fault.name is FaultName.CLOCK_OFFSET and 'in the future' in fault.message
    fault = loop.on_joint_state(loop.joints, THETA0, int(0.04e9), 0.5, 0.04)     # 0.46 s old
    assert fault.name is FaultName.CLOCK_OFFSET and 'in the past' in fault.message
    assert 'max_clock_offset 0.1 s' in fault.message
    # later states, on time, are taken: the future one never became the newest stamp
    out = feed(loop, THETA0, 0.6, 3)
    assert loop.mode is Mode.TRACKING and not out[-1].faults


def test_a_second_joint_state_publisher_pauses_and_a_new_sender_halts(loop_factory):
    loop = loop_factory(autostart=True, trajectory='hold')
    robot, other = ('/robot', b'\x01' * 16), ('/rosbag_player', b'\x02' * 16)
    loop.set_joint_state_publishers([robot])
    feed(loop, THETA0, 0.0, 3)
    loop.set_joint_state_publishers([robot, other])
    out = feed(loop, THETA0, 0.03, 2)[-1]
    assert loop.mode is Mode.PAUSED and np.all(out.theta_dot == 0.0)
    named = [f for f in out.faults if f.name is FaultName.MULTIPLE_JOINT_STATE_PUBLISHERS]
    assert named and '/robot' in named[0].message and '/rosbag_player' in named[0].message
    assert 'cannot start' in loop.start(0.05)
    loop.set_joint_state_publishers([robot])          # the other one went: resumes
    assert not feed(loop, THETA0, 0.06, 2)[-1].faults and loop.mode is Mode.TRACKING
    loop.set_joint_state_publishers([other])          # a new sender while tracking: halt
    out = feed(loop, THETA0, 0.09, 2)[-1]
    assert loop.mode is Mode.IDLE and 'sender changed from /robot to /rosbag_player' in \
        ' '.join(f.message for f in out.faults)


# --- the loop under faults and limits, against a MockArm ---------------------------------

def closed_loop(config, seconds, start_q=THETA0, control_hz=100.0, mock_hz=1000.0):
    """Run a ControlLoop against a MockArm on a simulated clock; return loop, mock, log."""
    loop = ControlLoop(config)
    mock = MockArm(loop.system.arm, np.array(start_q))
    log = []
    dt = 1.0 / mock_hz
    steps_per_period = int(round(mock_hz / control_hz))
    for i in range(int(seconds * mock_hz)):
        now = i * dt
        if i % steps_per_period == 0:
            loop.on_joint_state(ARM, mock.q.tolist(), int(now * 1e9), now)
            out = loop.step(now)
            mock.command(out.theta_dot, now)
            log.append(out)
        mock.integrate(now, dt)
    return loop, mock, log


def test_a_trajectory_into_a_joint_limit_is_scaled_before_the_limit(campaign):
    # alpha = 0 with raw scaling drives e0 into its 3.02 rad limit after ~5 s (paper setup)
    config = load_config(None, {'controller': 'qp', 'alpha': 0.0, 'scaling': 'raw',
                                'duration': 12.0, 'delay_compensation': False,
                                'constraint_anchor': 'body', 'self_motion_speed': 0.0})
    loop, mock, log = closed_loop(config, 12.0)
    arm = loop.system.arm
    assert mock.angle_clamps == 0                          # the mock never had to clamp
    assert np.all(mock.q <= arm.upper_limits_rad) and np.all(mock.q >= arm.lower_limits_rad)
    near = [o for o in log if any(f.name == 'near_joint_limit' for f in o.faults)]
    assert near and 'right_e0' in near[0].faults[-1].message
    assert max(np.abs(o.theta_dot).max() for o in log) <= 1.0 + 1e-9
    campaign('trajectory driving e0 into its angle limit (QP, alpha 0)', 1,
             'scaled or halted before the limit, diagnostics say which',
             f'no clamp in the mock, e0 max {mock.q[2]:.4f} <= 3.02 rad, "near_joint_limit" '
             f'({len(near)} periods) naming right_e0')


def test_near_a_singularity_the_controller_halts_and_says_so(campaign):
    # sigma_min(J_C) is 0.027 m at theta(0): a threshold above it puts the start 'near'
    config = load_config(None, {'controller': 'closed_form', 'singular_sigma_min': 0.03})
    loop, mock, log = closed_loop(config, 1.0)
    assert all(np.all(o.theta_dot == 0) for o in log)
    # autostart refuses to start where the controller could only halt, and says why
    reasons = {f.message for o in log for f in o.faults if f.name == 'start_failed'}
    assert reasons and all('smallest singular value of J_C / J_er' in r for r in reasons)
    assert loop.mode == 'idle'
    np.testing.assert_allclose(mock.q, THETA0)
    campaign('pose near a singularity of J_C (sigma_min below the threshold)', 1,
             'halt, diagnostics say which', 'zero command every period, "start_failed: cannot '
             'start: smallest singular value of J_C / J_er …"')


def test_a_pose_that_stays_singular_halts_the_task_after_resume_timeout():
    # the input is fine, the command is not: each period resumes and pauses again, and
    # the pause must still end in a halt, with its reason, and a goal's result
    loop = ControlLoop(load_config(None, {'controller': 'closed_form', 'autostart': False,
                                          'trajectory': 'hold'}))
    feed(loop, THETA0, 0.0, 2)
    loop.follow('a', ToolPathGoal(np.array([3.0]), np.array([[0.0, 0.0, 0.01]]),
                                  np.full((1, 3), np.nan), relative=True), 0.02)
    feed(loop, THETA0, 0.03, 5)
    assert loop.mode is Mode.TRACKING
    loop.controller.singular_sigma_min_m = 0.03          # sigma_min(J_C) is 0.027 m here
    timeout = loop.config.resume_timeout
    out = feed(loop, THETA0, 0.08, int((timeout + 0.2) / PERIOD))
    assert all(np.all(o.theta_dot == 0.0) for o in out)
    paused = [o for o in out if o.mode == Mode.PAUSED]
    assert paused and len(paused) <= timeout / PERIOD + 2
    assert loop.mode is Mode.IDLE
    (halt,) = [f for f in out[-1].faults if 'resume_timeout' in f.message]
    assert halt.name == FaultName.NEAR_SINGULARITY
    assert 'smallest singular value of J_C / J_er' in halt.message
    (result,) = loop.tasks.take_finished()
    assert result.code == GoalCode.STOPPED and 'resume_timeout' in result.message


def test_solver_trouble_falls_back_and_is_reported(campaign):
    config = load_config(None, {'controller': 'qp', 'qp_max_iter': 1, 'duration': 2.0})
    loop, mock, log = closed_loop(config, 2.0)
    fallbacks = [o for o in log if any(f.name == 'qp_fallback' for f in o.faults)]
    assert len(fallbacks) >= 150 and loop.fallbacks == len(fallbacks)
    assert max(np.abs(o.theta_dot).max() for o in log) <= 1.0 + 1e-9
    errors = [o.metrics['error_norm_mm'] for o in log if o.metrics]
    assert max(errors) < 5.0
    fast = load_config(None, {'controller': 'qp', 'duration': 2.0,
                              'figure8_period': 1.0, 'figure8_amplitude': [0.3, 0.3, 0.3]})
    _, _, fast_log = closed_loop(fast, 1.0)
    assert max(np.abs(o.theta_dot).max() for o in fast_log) <= 1.0 + 1e-9
    campaign('OSQP out of iterations (qp_max_iter 1)', len(log), 'fallback of section 6 '
             'counted and reported; speeds within limits',
             f'{len(fallbacks)} fallbacks counted, "qp_fallback" reported, max speed '
             f'{max(np.abs(o.theta_dot).max() for o in log):.2f} rad/s, error < 5 mm')
    campaign('trajectory that outruns the speed box (0.3 m at 1 s period)', len(fast_log),
             'speeds within limits', 'speed box held (slack absorbs the error bound)')


class FailingSolver:
    """The QP's solver, out of time in every period the driver marks ``failing``."""

    def __init__(self, solver):
        self.solver, self.failing = solver, False

    def warm_start(self, x, y):
        self.solver.warm_start(x, y)

    def solve(self, *args, **kwargs):
        if self.failing:
            return Solution(False, 'run time limit reached', np.zeros(1), True)
        return self.solver.solve(*args, **kwargs)


def run_with_time_outs(config, seconds, fails, stall=(0.0, 0.0)):
    """
    Run the QP loop against a MockArm, its solves out of time where ``fails(period)``.

    No joint state reaches the loop for ``stall`` (from, to) [s]. Return the chatter
    (`fallback_switches` over the tracked periods), the largest change of the command
    between tracked periods in a row [rad/s] and the largest tool error of the measured
    states after the first second [mm].
    """
    loop = ControlLoop(config)
    double = FailingSolver(loop.controller.solver)
    loop.controller.solver = double
    mock = MockArm(loop.system.arm, np.array(THETA0))
    fell_back, errors, largest, previous = [], [], 0.0, None
    for i in range(int(seconds * 1000)):
        now = i * 0.001
        if i % 10 == 0:
            if not stall[0] <= now < stall[1]:
                loop.on_joint_state(ARM, mock.q.tolist(), int(now * 1e9), now)
            double.failing = fails(i // 10)
            before = loop.fallbacks
            out = loop.step(now)
            mock.command(out.theta_dot, now)
            if out.metrics:
                fell_back.append(loop.fallbacks > before)
                if previous is not None:
                    largest = max(largest, float(np.abs(out.theta_dot - previous).max()))
                if now >= 1.0:
                    errors.append(out.metrics['error_norm_mm'])
            previous = out.theta_dot if out.metrics else None    # a halt stops at once
        mock.integrate(now, 0.001)
    assert loop.mode is Mode.TRACKING
    return fallback_switches(fell_back), largest, max(errors)


def test_intermittent_qp_time_outs_do_not_make_the_command_chatter():
    # out of time every third period: without the hold (paper.yaml) every one of them is
    # two switches and the command jumps by up to 1.04 rad/s; with it the first (an
    # isolated failure) costs its period, the second recurs and the hold backs off to 20
    # periods (a QP that keeps failing never solves that many in a row): three switches
    config = load_config(None, {'controller': 'qp', 'duration': 4.0})
    a_T = config.max_joint_acceleration * config.dt_s
    switches, largest, error_mm = run_with_time_outs(config, 4.0, lambda k: k % 3 == 2)
    assert switches == 3
    assert largest <= a_T * (1 + 1e-9)
    assert error_mm < 1.8                          # sqrt(3) delta, the band's corner
    paper = load_config(config_path('paper'), {'duration': 4.0})
    switches, largest, _ = run_with_time_outs(paper, 4.0, lambda k: k % 3 == 2)
    assert switches > 200 and largest > 0.5        # what the hold removes
    # seeded random time-outs in 30 % of the periods: the same
    rare = np.random.default_rng(1).random(400) < 0.3
    switches, largest, error_mm = run_with_time_outs(config, 4.0, lambda k: rare[k])
    assert switches <= 10 and largest <= a_T * (1 + 1e-9) and error_mm < 1.8
    # isolated time-outs (one in 200 periods, as a busy machine gives): one period each
    switches, _, _ = run_with_time_outs(config, 4.0, lambda k: k % 200 == 100)
    assert switches == 2 * 2


def test_after_a_300_ms_stall_time_outs_give_one_fallback_episode():
    # no joint state for 300 ms (the loop pauses, then resumes on fresh states), then the
    # QP out of time every other period for 0.3 s: one fallback episode, not 30 switches
    config = load_config(None, {'controller': 'qp', 'duration': 4.0})
    a_T = config.max_joint_acceleration * config.dt_s
    hold = int(round(config.qp_fallback_hold / config.dt_s))

    def fails(k):
        return 230 <= k < 260 and k % 2 == 0
    switches, largest, error_mm = run_with_time_outs(config, 4.0, fails, stall=(2.0, 2.3))
    assert switches == 4                # its first failure alone, then one episode of 28 + hold
    assert hold == 20 and largest <= a_T * (1 + 1e-9) and error_mm < 1.8


def test_every_command_is_finite_within_limits_and_keeps_the_constraint(campaign):
    system = build_constrained_arm(load_config(None))
    arm = system.arm
    count = {'closed_form': 0, 'qp': 0}

    @settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(q=st.lists(st.floats(0.0, 1.0), min_size=7, max_size=7),
           amplitude=st.lists(st.floats(-0.1, 0.1), min_size=3, max_size=3),
           period=st.floats(2.0, 80.0), t=st.floats(0.0, 40.0),
           alpha=st.floats(0.0, 1.0), name=st.sampled_from(['closed_form', 'qp']))
    def every_command(q, amplitude, period, t, alpha, name):
        config = load_config(None, {'alpha': alpha, 'figure8_amplitude': amplitude,
                                    'figure8_period': period})
        q = arm.lower_limits_rad + np.array(q) * (arm.upper_limits_rad - arm.lower_limits_rad)
        try:
            evaluation = system.evaluate(q)
        except SingularConfiguration:
            return
        controller = build_controller(config, system, name)
        controller.start(evaluation, build_trajectory(config, evaluation.tool_position_m))
        command = controller.compute(evaluation, t).theta_dot
        assert np.all(np.isfinite(command))
        assert np.all(np.abs(command) <= arm.speed_limits_rad_s + 1e-12)
        assert np.abs(evaluation.constraint_velocity(command)).max() <= 1e-9
        count[name] += 1

    every_command()
    # hypothesis really exercised both controllers on non-singular poses
    assert count['closed_form'] >= 5 and count['qp'] >= 5, count
    campaign('random poses and figure-8s (hypothesis), both controllers',
             sum(count.values()), 'finite, within speed limits, constraint velocity '
             'H J_C theta_dot within 1e-9 m/s', 'held for every example '
             f"({count['closed_form']} closed-form, {count['qp']} QP)")


# --- a constraint plane given in the base frame; a waypoints run's end ---------------------

def test_start_is_refused_with_the_distance_of_c_from_a_given_plane(loop_factory):
    start = build_constrained_arm(load_config(None, {})).evaluate(THETA0, False)
    normal = np.array(start.constraint_normals_base[0])
    for offset_m, why in ((0.0123, 'cannot start: C is 12.3 mm from constraint_plane '
                                   '(constraint_tolerance 1 mm)'), (0.0005, '')):
        point = (start.constraint_position_m + offset_m * normal).tolist()
        loop = loop_factory(autostart=False, constraint_plane_point=tuple(point),
                            constraint_plane_normals=tuple(normal.tolist()))
        feed(loop, THETA0, 0.0, 1)
        assert loop.start(0.0) == why
        if not why:                    # the run's plane is the one given, in B
            assert loop.start_anchor.p_C0 == pytest.approx(point)
            assert loop.anchor.H_B == pytest.approx(normal[None])


def test_a_waypoints_run_is_done_at_the_files_end(loop_factory, tmp_path):
    path = tmp_path / 'path.csv'
    path.write_text('t,x,y,z\n0,0,0,0\n0.3,0.005,0,0\n')
    loop = loop_factory(autostart=True, trajectory='waypoints', waypoints_file=str(path))
    assert loop.duration_s == 0.3
    modes = [out.mode for out in feed(loop, THETA0, 0.0, 40)]
    assert modes.index(Mode.DONE) == 31            # tracks t = 0 .. 0.30 s: 31 periods
