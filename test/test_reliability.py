"""
The loop under faults and limits, without ROS: it never sends an unsafe command.

A `ControlLoop` against a `MockArm` on a simulated clock (a trajectory into a joint
limit, a pose near a singularity, an OSQP out of iterations) and hypothesis over random
poses and figure-8s for both controllers. Each test records a row of doc/reliability.md's
reliability table (`campaign` fixture; the table of the last run is written to
out/reliability.md); the node-level scenarios are in test_controller_node.py and
test_mock_baxter.py.
"""

from baxter_constrained_ctrl.errors import SingularConfiguration
from baxter_constrained_ctrl.factory import build_constrained_arm, build_controller, \
    build_trajectory
from baxter_constrained_ctrl.params import load_config
from baxter_constrained_ctrl.runtime.control_loop import ControlLoop
from baxter_constrained_ctrl.runtime.mock_arm import MockArm
from helpers import THETA0
from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
from ros_probe import ARM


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
