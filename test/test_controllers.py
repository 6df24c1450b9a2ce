"""Both controllers on the paper's settings, the trade-off, the fallback, limit scaling."""

from baxter_constrained_ctrl.controllers.base import Command, Status
from baxter_constrained_ctrl.controllers.limits import JointLimits, scale_into_limits
from baxter_constrained_ctrl.controllers.osqp_solver import Solution
from baxter_constrained_ctrl.errors import InvalidParameter
from baxter_constrained_ctrl.factory import (
    build_constrained_arm, build_controller, build_trajectory)
from baxter_constrained_ctrl.offline.closed_loop import PlantTiming, simulate_plant
from baxter_constrained_ctrl.offline.simulation import simulate
from baxter_constrained_ctrl.params import load_config
from baxter_constrained_ctrl.resources import config_path
from helpers import central_difference, default_config, THETA0
import numpy as np
from pin_reference import Reference
import pytest

PAPER = load_config(config_path('paper'))


def assert_tracks_and_keeps_everything(report, max_error_mm=2.0):
    assert report.max_abs_error_mm <= max_error_mm
    assert report.max_constraint_velocity_mm_s <= 1e-6
    assert report.joint_limit_violations == 0
    assert report.speed_limit_violations == 0
    assert report.fallbacks == 0


def test_closed_form_tracks_the_paper_trajectory():
    report = simulate(PAPER, 'closed_form')
    assert report.steps == 4000
    assert_tracks_and_keeps_everything(report)
    # FORMULATION.md section 8: W_M within a few per cent of the paper's 0.156,
    # W_C about a quarter above its 196.8
    assert report.W_M == pytest.approx(0.156, rel=0.06)
    assert 1.1 * 196.781 < report.W_C < 1.4 * 196.781


@pytest.fixture(scope='module')
def qp_runs():
    runs = {}
    for scaling in ('raw', 'normalized'):
        for alpha in (0.0, 0.5, 1.0):
            runs[scaling, alpha] = simulate(PAPER.with_values(scaling=scaling, alpha=alpha), 'qp')
    return runs


@pytest.mark.parametrize('scaling', ['raw', 'normalized'])
@pytest.mark.parametrize('alpha', [0.0, 0.5, 1.0])
def test_qp_tracks_the_paper_trajectory(qp_runs, scaling, alpha):
    assert_tracks_and_keeps_everything(qp_runs[scaling, alpha])


@pytest.mark.parametrize('scaling', ['raw', 'normalized'])
def test_qp_honours_the_trade_off(qp_runs, scaling):
    assert qp_runs[scaling, 1.0].W_M > qp_runs[scaling, 0.0].W_M
    assert qp_runs[scaling, 0.0].W_C > qp_runs[scaling, 1.0].W_C


# The constraint from the positions the arm reached (the commands above are checked with
# the J_C that built them, which proves nothing about the arm): C and the plane's normal
# straight from Pinocchio and the URDF (pin_reference), at the configurations recorded.
REFERENCE = Reference()


@pytest.fixture(scope='module')
def recorded_runs():
    """Return the 40 s runs with their records: paper (body anchor) and default (world)."""
    return {(mode, name): simulate(config, name, keep_records=True)
            for mode, config in (('body', PAPER), ('world', default_config()))
            for name in ('closed_form', 'qp')}


def positions_of_C(report):
    qs = [r.q for r in report.records]
    return (np.array([REFERENCE.c_position(q) for q in qs]),
            np.array([REFERENCE.c_normal(q) for q in qs]))


@pytest.mark.parametrize('name', ['closed_form', 'qp'])
def test_body_anchor_C_moves_along_its_plane_in_the_positions_reached(recorded_runs, name):
    report = recorded_runs['body', name]
    assert PAPER.constraint_anchor == 'body' and report.steps == 4000
    p_C, normal = positions_of_C(report)
    step = np.diff(p_C, axis=0)
    along_normal = np.einsum('ij,ij->i', normal[:-1], step)      # n(k) . (p_C(k+1) - p_C(k))
    v_n = np.abs(along_normal) / PAPER.dt_s
    v_plane = np.linalg.norm(step - along_normal[:, None] * normal[:-1], axis=1) / PAPER.dt_s
    # the command keeps n . v_C = 0 at theta(k); what is left over one period is second
    # order in T: measured max 0.0007 mm/s (closed form), 0.18 mm/s (QP, raw scaling,
    # self-motion unbounded), while C moves along its plane at up to 10 / 237 mm/s
    assert v_n.max() < 1e-3                                      # < 1 mm/s
    assert v_plane.max() > 5e-3 and v_n.max() < 0.01 * v_plane.max()


@pytest.mark.parametrize('name', ['closed_form', 'qp'])
def test_world_anchor_C_stays_on_its_start_plane_in_the_positions_reached(recorded_runs,
                                                                          name):
    report = recorded_runs['world', name]
    p_C, normal = positions_of_C(report)
    deviation = np.abs((p_C - p_C[0]) @ normal[0])
    # measured max 8e-5 mm (closed form), 2.4e-4 mm (QP); in body mode the QP's C drifts
    # 125 mm off that plane over the same run
    assert deviation.max() <= 1e-5                               # <= 0.01 mm
    assert report.max_constraint_error_mm == pytest.approx(deviation.max() * 1e3,
                                                           rel=1e-6, abs=1e-9)
    assert np.ptp(p_C @ normal[0]) <= 1e-5 < np.ptp(p_C[:, 0])   # C itself did move


def test_qp_commands_stay_in_the_speed_box_and_reach_it(recorded_runs):
    report = recorded_runs['body', 'qp']
    assert PAPER.scaling == 'raw' and PAPER.self_motion_speed == 0.0
    assert PAPER.qp_speed_limit == 1.0
    speeds = np.array([np.abs(r.theta_dot).max() for r in report.records])
    assert speeds.max() <= 1.0 + 1e-9
    # the box is really active (a QP that ignored it would command more than 1 rad/s here)
    assert report.speed_box_fraction > 0.0
    assert np.sum(speeds >= 1.0 - 1e-3) == round(report.speed_box_fraction * report.steps)


@pytest.mark.parametrize('name', ['closed_form', 'qp'])
def test_nullspace_constrained_jacobian_tracks_and_keeps_the_constraint(name):
    config = default_config(constrained_jacobian='nullspace', duration=5.0)
    system = build_constrained_arm(config)
    evaluation = system.evaluate(THETA0)
    assert evaluation.J_er.shape == (3, 6)                # [J_E1 N, J_E2], N is 4 x 3
    np.testing.assert_allclose(evaluation.N.T @ evaluation.N, np.eye(3), atol=1e-12)
    report = simulate(config, name, system, keep_records=True)
    assert report.constrained_jacobian == 'nullspace' and report.steps == 500
    assert report.fallbacks == report.singular_steps == 0
    # tracking within delta = 1 mm per axis (the QP's bound; the closed form, with its
    # gain, stays well inside it: 0.003 mm measured); 1.0002 mm measured for the QP, the
    # second-order residual of its linear prediction
    assert report.max_abs_error_mm <= (1.01 if name == 'qp' else 0.01)
    p_C, normal = positions_of_C(report)
    assert np.abs((p_C - p_C[0]) @ normal[0]).max() <= 1e-5  # <= 0.01 mm (2.5e-4 measured)
    # the null-space index, not the paper's: w_C is bounded (about 0.9 here, not 60)
    assert report.W_C < 0.1 * simulate(config.with_values(constrained_jacobian='paper'),
                                       name).W_C


def start(config, name):
    system = build_constrained_arm(config)
    controller = build_controller(config, system, name)
    evaluation = system.evaluate(THETA0)
    controller.start(evaluation, build_trajectory(config, evaluation.tool_position_m))
    return system, controller, evaluation


def test_osqp_running_out_of_iterations_falls_back_to_the_saturated_closed_form():
    report = simulate(PAPER.with_values(qp_max_iter=1, duration=0.5), 'qp', keep_records=True)
    assert report.fallbacks == report.steps == 50
    assert all(r.status == 'fallback' and 'maximum iterations' in r.detail
               for r in report.records)
    assert max(np.abs(r.theta_dot).max() for r in report.records) <= 1.0 + 1e-12
    assert report.max_constraint_velocity_mm_s <= 1e-6
    assert report.max_abs_error_mm <= 2.0          # the closed form still tracks


def test_the_direct_osqp_path_gives_the_wrappers_results():
    system = build_constrained_arm(PAPER)
    direct, public = (build_controller(PAPER, system, 'qp') for _ in range(2))
    public.solver._direct = None                  # what a release without _solver would do
    assert direct.solver._direct is not None
    q = THETA0.copy()
    evaluation = system.evaluate(q)
    trajectory = build_trajectory(PAPER, evaluation.tool_position_m)
    for controller in (direct, public):
        controller.start(evaluation, trajectory)
    for i in range(100):
        t = i * PAPER.dt_s
        a, b = direct.compute(evaluation, t), public.compute(evaluation, t)
        assert a.status is b.status is Status.SOLVED
        np.testing.assert_array_equal(a.theta_dot, b.theta_dot)
        q = q + a.theta_dot * PAPER.dt_s
        evaluation = system.evaluate(q)


def test_a_stalled_warm_start_is_retried_cold_before_falling_back(monkeypatch):
    _, controller, evaluation = start(PAPER, 'qp')
    solve, warm_starts, calls = controller.solver.solve, [], []

    def stalls_once(*args):
        calls.append(args)
        if len(calls) == 1:
            return Solution(False, 'maximum iterations reached', np.zeros(controller.nz + 3))
        return solve(*args)
    monkeypatch.setattr(controller.solver, 'solve', stalls_once)
    monkeypatch.setattr(controller.solver, 'warm_start',
                        lambda x, y: warm_starts.append((x.copy(), y.copy())))
    command = controller.compute(evaluation, 0.0)
    assert (controller.cold_restarts, controller.fallbacks) == (1, 0)
    assert command.status is Status.SOLVED
    assert len(warm_starts) == 1 and not np.any(warm_starts[0][0]) and not np.any(
        warm_starts[0][1])


def test_an_infeasible_qp_falls_back_and_is_counted():
    system, controller, _ = start(PAPER, 'qp')
    beyond = THETA0.copy()
    beyond[3] = system.arm.upper_limits_rad[3] + 0.05     # e1 past its limit by 0.05 rad
    command = controller.compute(system.evaluate(beyond), 0.0)
    assert command.status is Status.FALLBACK
    assert 'outside its angle range' in command.detail
    assert controller.fallbacks == 1
    assert command.theta_dot[3] <= 0.0                      # never further out
    assert np.abs(command.theta_dot).max() <= 1.0


def test_qp_commands_keep_the_constraint_to_rounding():
    system, controller, evaluation = start(PAPER.with_values(alpha=0.3), 'qp')
    command = controller.compute(evaluation, 0.0)
    assert command.status is Status.SOLVED
    assert np.abs(evaluation.constraint_velocity(command.theta_dot)).max() < 1e-12


def test_closed_form_command_is_eq_8_with_the_pseudo_inverse():
    system = build_constrained_arm(PAPER)
    controller = build_controller(PAPER, system, 'closed_form')
    start = system.evaluate(THETA0, False)
    trajectory = build_trajectory(PAPER, start.tool_position_m)
    controller.start(start, trajectory)
    rng = np.random.default_rng(4)
    for t in rng.uniform(0.0, 40.0, size=50):
        ev = system.evaluate(THETA0 + rng.uniform(-0.1, 0.1, size=7), False)
        p_d, p_d_dot = trajectory.sample(t)
        u_c = ev.tool_rotation.T @ (PAPER.kp * (p_d - ev.tool_position_m) + p_d_dot)
        y = np.linalg.pinv(ev.J_er) @ u_c
        expected = np.concatenate((ev.M @ y[:2], y[2:]))
        command = controller.raw_command(ev, t)
        assert command.status is Status.SOLVED
        np.testing.assert_allclose(command.theta_dot, expected, rtol=1e-10, atol=1e-13)


def test_closed_form_halts_near_a_singularity():
    config = PAPER.with_values(singular_sigma_min=0.03)   # sigma_min(J_C) is 0.027 at theta(0)
    system, controller, evaluation = start(config, 'closed_form')
    command = controller.compute(evaluation, 0.0)
    assert command.status is Status.SINGULAR
    np.testing.assert_array_equal(command.theta_dot, 0.0)


def test_sqp_reference_tracks_a_short_run():
    report = simulate(PAPER.with_values(duration=0.3, alpha=1.0), 'sqp')
    assert report.max_abs_error_mm <= 2.0
    assert report.speed_limit_violations == 0 and report.joint_limit_violations == 0
    assert report.fallbacks <= 0.1 * report.steps      # SLSQP itself solves the periods


def test_sqp_chain_jacobian_matches_central_differences():
    system = build_constrained_arm(PAPER)
    controller = build_controller(PAPER, system, 'sqp')
    rng = np.random.default_rng(5)
    for _ in range(10):
        q = THETA0 + rng.uniform(-0.2, 0.2, size=7)
        theta_dot = rng.uniform(-1.0, 1.0, size=7)

        def chain(x):
            return system.evaluate(q + x * PAPER.dt_s, False).constraint_velocity(x)
        analytic = controller.chain_jacobian(system.evaluate(q + theta_dot * PAPER.dt_s),
                                             theta_dot)
        numeric = central_difference(chain, theta_dot)
        np.testing.assert_allclose(analytic, numeric, atol=1e-7)


def test_scaling_into_limits_keeps_direction_and_respects_every_limit():
    speed = np.full(7, 1.0)
    lower, upper = -np.ones(7), np.ones(7)
    q = np.zeros(7)
    theta_dot = np.array([2.0, -0.5, 0, 0, 0, 0, 0.1])
    scaled = scale_into_limits(theta_dot, q, 0.01, speed, lower, upper)
    assert scaled.factor == pytest.approx(0.5) and scaled.limited_by == 'speed'
    np.testing.assert_allclose(scaled.theta_dot, theta_dot * 0.5)
    near = q.copy()
    near[0] = 0.999                                        # 1 mrad from the upper limit
    scaled = scale_into_limits(np.array([0.5, 0, 0, 0, 0, 0, 0.2]), near, 0.01, speed,
                               lower, upper)
    assert scaled.limited_by == 'angle'
    assert near[0] + scaled.theta_dot[0] * 0.01 <= 1.0 + 1e-15
    outside = q.copy()
    outside[0] = 1.2                                       # already beyond: may only go back
    assert scale_into_limits(np.full(7, 0.1), outside, 0.01, speed, lower, upper).factor == 0
    assert scale_into_limits(np.full(7, -0.1), outside, 0.01, speed, lower, upper).factor == 1
    bad = scale_into_limits(np.array([np.nan, 0, 0, 0, 0, 0, 0]), q, 0.01, speed, lower, upper)
    np.testing.assert_array_equal(bad.theta_dot, 0.0)


def test_limit_change_moves_a_command_at_most_a_t_per_joint_and_keeps_halts():
    limits = JointLimits(-np.ones(3), np.ones(3), np.full(3, 2.0), acceleration=5.0)
    previous = np.array([0.1, 0.0, -0.1])
    wanted = Command(np.array([0.6, 0.02, -0.1]), Status.SOLVED)
    moved = limits.limit_change(wanted, previous, 0.01)       # a T = 0.05 rad/s
    assert moved.status is Status.ACCELERATION_LIMITED and 'acceleration limit 5' in \
        moved.detail
    np.testing.assert_allclose(moved.theta_dot, previous + 0.1 * (wanted.theta_dot - previous))
    assert np.abs(moved.theta_dot - previous).max() == pytest.approx(0.05)
    assert limits.limit_change(wanted, None, 0.01) is wanted      # unknown: unlimited
    halt = Command(np.zeros(3), Status.SINGULAR)
    assert limits.limit_change(halt, previous, 0.01) is halt      # a halt stops at once
    small = Command(previous + 0.01, Status.SOLVED)
    assert limits.limit_change(small, previous, 0.01) is small
    with pytest.raises(InvalidParameter, match='acceleration limits must be > 0'):
        JointLimits(-np.ones(3), np.ones(3), np.ones(3), acceleration=-1.0)


@pytest.mark.parametrize('name', ['closed_form', 'qp'])
def test_a_start_from_rest_ramps_up_by_the_acceleration_limit(name):
    config = load_config(None, {'max_joint_acceleration': 0.5, 'kp': 50.0})
    system, controller, evaluation = start(config, name)
    step = 0.5 * config.dt_s
    trajectory = build_trajectory(config, evaluation.tool_position_m + [0.0, 0.02, 0.0])
    controller.start(evaluation, trajectory)               # 2 cm off the path: a lunge
    previous, q = np.zeros(7), THETA0.copy()
    for i in range(20):
        command = controller.compute(system.evaluate(q), i * config.dt_s, previous)
        assert np.abs(command.theta_dot - previous).max() <= step * (1 + 1e-5)
        previous, q = command.theta_dot, q + command.theta_dot * config.dt_s
    assert 'acceleration limit' in command.detail
    assert 0.5 * 20 * step < np.abs(previous).max() <= 20 * step * (1 + 1e-5)   # ramping


def test_the_speed_box_holds_for_the_closed_form_too():
    # config/baxter.yaml's 0.3 rad/s box, a closed form asked for a 2 cm correction
    config = load_config(config_path('baxter'), {'controller': 'closed_form', 'kp': 90.0,
                                                 'max_joint_acceleration': 0.0})
    system, controller, evaluation = start(config, 'closed_form')
    controller.start(evaluation, build_trajectory(
        config, evaluation.tool_position_m + [0.0, 0.02, 0.0]))
    raw = controller.raw_command(evaluation, 0.0).theta_dot
    command = controller.compute(evaluation, 0.0)
    assert np.abs(raw).max() > 1.0                        # what eq. 8 asks for
    assert np.abs(command.theta_dot).max() == pytest.approx(0.3)
    assert command.status is Status.SPEED_SCALED


def test_the_error_bound_as_a_contraction_keeps_the_qp_stable_with_three_periods_of_lag():
    # 500 Hz, the commands reaching the arm 6 ms (three periods) after their period began,
    # a delay the controller does not know (command_latency 0): the paper's one-period
    # bound undoes each misprediction at once, and the loop rings up
    timing = PlantTiming(publish_rate_hz=500.0, latency_s=0.002, command_latency_s=0.006)
    config = load_config(None, {'rate_hz': 500.0, 'duration': 8.0})
    contraction = simulate_plant(config, 'qp', 'kinematic', timing)
    assert contraction.fallbacks == 0 and contraction.max_abs_error_after_settle_mm < 2.0
    one_period = simulate_plant(config.with_values(error_time_constant=0.0), 'qp',
                                'kinematic', timing)
    assert one_period.max_abs_error_after_settle_mm > 20.0
