"""
The QP controller's objective (controllers/qp.py, FORMULATION.md section 6), checked from outside.

The indices, Jacobians and the trajectory are recomputed here from Pinocchio and the URDF
(pin_reference) and from eq. 22, not through the package: the objective's gradient against
central differences of ``alpha w_M / s_M + (1 - alpha) w_C^mu / s_C``, the normalised
scales against the indices at the start pose, and the solution of a period against
every feasible direction that could lower ``1/2 lambda |theta_dot|^2 - T g . theta_dot``.
"""

from baxter_constrained_ctrl.controllers.base import Gains, Status
from baxter_constrained_ctrl.controllers.fallback_hold import FallbackHold
from baxter_constrained_ctrl.controllers.osqp_solver import Solution
from baxter_constrained_ctrl.controllers.qp import ANGLE_MARGIN_RAD
from baxter_constrained_ctrl.factory import (
    build_constrained_arm, build_controller, build_trajectory)
from baxter_constrained_ctrl.offline.simulation import simulate
from baxter_constrained_ctrl.params import load_config
from baxter_constrained_ctrl.resources import config_path
from helpers import THETA0
import numpy as np
from pin_reference import central_gradient, Reference
import pytest
from scipy.linalg import null_space

PAPER = load_config(config_path('paper'))      # raw scaling, body anchor, v_sm = 0
REFERENCE = Reference()


def weighted_indices(q, alpha, s_M, s_C):
    """Return ``alpha w_M / s_M + (1 - alpha) w_C^mu / s_C`` at ``q`` (from the URDF)."""
    return (alpha * REFERENCE.w_M(q) / s_M
            + (1.0 - alpha) * REFERENCE.w_C_damped(q, PAPER.wc_damping) / s_C)


class FixedSolution:
    """A solver that returns ``solution`` whatever it is asked."""

    def __init__(self, solution):
        self.solution = solution

    def warm_start(self, x, y):
        pass

    def solve(self, *args, **kwargs):
        return self.solution


def started(config, q0=THETA0):
    """Return the arm and a QP controller started at ``q0`` on the configured trajectory."""
    system = build_constrained_arm(config)
    controller = build_controller(config, system, 'qp')
    evaluation = system.evaluate(q0)
    controller.start(evaluation, build_trajectory(config, evaluation.tool_position_m))
    return system, controller


@pytest.fixture(scope='module')
def paper_poses():
    """(t, q) of five periods of the paper's QP run: the speed box is active in the first."""
    report = simulate(PAPER.with_values(duration=25.0), 'qp', keep_records=True)
    return [(report.records[i].t, report.records[i].q) for i in (0, 10, 100, 1000, 2400)]


@pytest.mark.parametrize('scaling', ['raw', 'normalized'])
@pytest.mark.parametrize('alpha', [0.0, 0.3, 1.0])
def test_objective_gradient_is_the_central_difference_of_the_weighted_indices(
        paper_poses, scaling, alpha):
    system, controller = started(PAPER.with_values(scaling=scaling, alpha=alpha))
    s_M, s_C = controller.scale_M, controller.scale_C
    for _, q in paper_poses:
        g = controller.objective_gradient(system.evaluate(q))
        numeric = central_gradient(lambda x: weighted_indices(x, alpha, s_M, s_C), q)
        assert np.linalg.norm(g - numeric) < 1e-5 * np.linalg.norm(numeric)


def test_normalized_scales_are_the_indices_at_the_start_and_alpha_weighs_both():
    config = PAPER.with_values(scaling='normalized')
    system, controller = started(config)
    start = system.evaluate(THETA0)
    w_M0, w_C0 = REFERENCE.w_M(THETA0), REFERENCE.w_C_damped(THETA0, config.wc_damping)
    assert controller.scale_M == start.w_M == pytest.approx(w_M0, rel=1e-12)
    assert controller.scale_C == start.w_C_damped == pytest.approx(w_C0, rel=1e-12)
    # fixed for the run: a period at another pose does not move them
    elsewhere = system.evaluate(THETA0 + 0.05)
    controller.compute(elsewhere, 0.5)
    assert (controller.scale_M, controller.scale_C) == (start.w_M, start.w_C_damped)
    # each index divided by its start value: the two terms of g are of one size (their
    # norms 1.39 and 2.24 at theta(0)), so alpha weighs both
    grad_M = central_gradient(REFERENCE.w_M, THETA0) / w_M0
    grad_C = central_gradient(lambda q: REFERENCE.w_C_damped(q, config.wc_damping),
                              THETA0) / w_C0
    assert 0.3 < np.linalg.norm(grad_M) / np.linalg.norm(grad_C) < 3.0
    for alpha in (0.0, 0.25, 0.5, 1.0):
        controller.gains = Gains(kp=config.kp, alpha=alpha, delta_m=config.delta)
        np.testing.assert_allclose(controller.objective_gradient(start),
                                   alpha * grad_M + (1 - alpha) * grad_C,
                                   rtol=0, atol=1e-5 * np.linalg.norm(grad_C))
    # raw: s = 1, and w_C's gradient is a thousand times w_M's: alpha hardly weighs w_M
    _, raw = started(PAPER)
    assert (raw.scale_M, raw.scale_C) == (1.0, 1.0)
    assert np.linalg.norm(start.grad_w_M) < 1e-2 * np.linalg.norm(start.grad_w_C_damped)
    # a new run at another pose takes that pose's indices
    other = THETA0 + np.array([0.1, -0.1, 0.05, 0.1, 0.0, 0.1, 0.0])
    _, restarted = started(config, other)
    assert restarted.scale_M == pytest.approx(REFERENCE.w_M(other), rel=1e-12)
    assert restarted.scale_C == pytest.approx(
        REFERENCE.w_C_damped(other, config.wc_damping), rel=1e-12)


def desired(t):
    """Paper eq. 22 relative to the tool at theta(0) [m]."""
    w = 2 * np.pi / 40.0
    return REFERENCE.tool_position(THETA0) + np.array(
        [0.015 * np.sin(w * t), 0.066 * np.cos(2 * w * t) - 0.066, 0.030 * np.sin(2 * w * t)])


def test_the_qp_solution_is_optimal_among_feasible_directions(paper_poses):
    T, delta, lam, alpha = PAPER.dt_s, PAPER.delta, PAPER.qp_lambda, PAPER.alpha
    system, controller = started(PAPER)
    lower = REFERENCE.model.lowerPositionLimit + ANGLE_MARGIN_RAD
    upper = REFERENCE.model.upperPositionLimit - ANGLE_MARGIN_RAD
    rng = np.random.default_rng(7)
    for t, q in paper_poses:
        command = controller.compute(system.evaluate(q), t)
        assert command.status in (Status.SOLVED, Status.SPEED_SCALED), command.detail
        x = command.theta_dot
        # the problem of this period, recomputed: g, the constraint's null space, (17), box
        g = central_gradient(lambda y: weighted_indices(y, alpha, 1.0, 1.0), q)
        J_C, J_p = REFERENCE.J_C(q), REFERENCE.J_p(q)
        Z = np.zeros((7, 6))
        Z[:4, :3] = null_space(J_C[1:2])            # H = [0, 1, 0] in C: n . v_C = 0
        Z[4:, 3:] = np.eye(3)
        r = desired(t + T) - REFERENCE.tool_position(q) - J_p @ x * T
        lo = np.maximum((lower - q) / T, -PAPER.qp_speed_limit)
        hi = np.minimum((upper - q) / T, PAPER.qp_speed_limit)
        assert abs(J_C[1] @ x[:4]) < 1e-12
        assert np.all(x >= lo - 1e-9) and np.all(x <= hi + 1e-9)
        assert np.abs(r).max() <= delta + 1e-8                  # the slack stayed at 0
        # directions that keep (18) and, to first order, every active bound
        directions = Z @ rng.normal(size=(6, 20000))
        keep = np.ones(directions.shape[1], dtype=bool)
        change = -(J_p @ directions) * T                       # of r
        for a in np.flatnonzero(np.abs(r) >= delta - 1e-7):
            keep &= np.sign(r[a]) * change[a] <= 0.0
        for j in np.flatnonzero(x >= hi - 1e-5):
            keep &= directions[j] <= 0.0
        for j in np.flatnonzero(x <= lo + 1e-5):
            keep &= directions[j] >= 0.0
        assert keep.sum() >= 100                               # enough directions tried
        D = directions[:, keep] / np.linalg.norm(directions[:, keep], axis=0)
        # first order: no feasible direction descends (0.0005 to 0.0026 is the smallest
        # slope measured; a sign error in g gives -0.01 to -0.06)
        slope = (lam * x - T * g) @ D
        assert slope.min() > -1e-6, (t, slope.min())

        def objective(y):
            return 0.5 * lam * y @ y - T * g @ y
        # and a step of 1e-3 rad/s along each of them that stays feasible does not lower it
        for step in D.T * 1e-3:
            y = x + step
            r_y = r - J_p @ step * T
            if np.all(np.abs(r_y) <= np.maximum(delta, np.abs(r))) and np.all(y <= hi) \
                    and np.all(y >= lo):
                assert objective(y) >= objective(x) - 1e-12


def test_out_of_time_the_period_falls_back_at_once_and_keeps_the_constraint():
    # the live node limits each OSQP solve to qp_time_limit * T; 1e-7 T (1 ns) cannot
    # hold one iteration, so every period is out of time
    config = load_config(None, {'qp_time_limit': 1e-7})
    system = build_constrained_arm(config)
    offline, live = (build_controller(config, system, 'qp', live=flag) for flag in (False, True))
    assert offline.time_limit_s == 0.0 and live.time_limit_s == pytest.approx(1e-9)
    start = system.evaluate(THETA0)
    trajectory = build_trajectory(config, start.tool_position_m)
    q = THETA0 + 1e-4
    for controller in (offline, live):
        controller.start(start, trajectory)
    evaluation = system.evaluate(q, True)
    solved = offline.compute(evaluation, 0.5)
    timed_out = live.compute(evaluation, 0.5)
    assert solved.status is not Status.FALLBACK and offline.fallbacks == 0
    assert timed_out.status is Status.FALLBACK and 'run time limit reached' in timed_out.detail
    assert live.fallbacks == 1 and live.cold_restarts == 0       # no second solve
    assert np.abs(evaluation.constraint_jacobian @ timed_out.theta_dot).max() < 1e-12
    assert np.abs(timed_out.theta_dot).max() <= config.qp_speed_limit + 1e-12


def test_after_a_time_out_the_fallback_holds_until_the_qp_has_solved_the_hold():
    # qp_fallback_hold 3 T: an isolated failure costs its own period; one within two
    # solved periods of it recurs: the fallback through two solved periods (the back-off's
    # first hold), then the QP's own command
    config = load_config(None, {'qp_fallback_hold': 0.03})
    system, controller = started(config)
    solver = controller.solver
    out_of_time = Solution(False, 'run time limit reached', np.zeros(1), True)
    evaluation = system.evaluate(THETA0 + 1e-4, True)
    pattern = [True, False, False, True, False, False, False, False]   # True: out of time
    statuses, details, previous = [], [], None
    for i, fails in enumerate(pattern):
        controller.solver = FixedSolution(out_of_time) if fails else solver
        command = controller.compute(evaluation, 0.01 * i, previous)
        statuses.append(command.status is Status.FALLBACK)
        details.append(command.detail)
        previous = command.theta_dot
    assert statuses == [True, False, False, True, True, True, False, False]
    assert 'held after a recurring QP failure: solved 1 of 2' in details[4]
    assert 'held after a recurring QP failure: solved 2 of 2' in details[5]
    assert controller.fallbacks == 4
    controller.start(evaluation, controller.trajectory)       # a new run forgets it
    assert controller.compute(evaluation, 0.0).status is not Status.FALLBACK


def test_the_paper_falls_back_for_the_failed_period_only():
    assert PAPER.qp_fallback_hold == 0.0
    hold = FallbackHold(PAPER.qp_fallback_hold, PAPER.dt_s)
    hold.failed()
    assert hold.use_solution()
    hold = FallbackHold(0.2, 0.002)                 # seconds: 100 periods at 500 Hz
    assert hold.periods == 100
    hold.failed()                                   # isolated: its own period only
    assert hold.use_solution()


def test_the_live_loop_builds_a_time_limited_qp_and_offline_runs_do_not():
    from baxter_constrained_ctrl.runtime.control_loop import ControlLoop
    config = load_config(None, {'controller': 'qp', 'rate_hz': 500.0})
    assert ControlLoop(config, live=True)._controller.time_limit_s == pytest.approx(0.25 * 0.002)
    assert ControlLoop(config)._controller.time_limit_s == 0.0


def test_the_error_band_narrows_linearly_to_half_the_goal_tolerance_at_rest():
    # doc/converge_at_rest.md: delta_eff = delta_r + (delta - delta_r) min(1, |p_d'| / v_r)
    config = load_config(config_path('controller'), {'delta': 1e-3, 'goal_tolerance': 1e-4,
                                                     'rest_speed': 0.002})
    _, controller = started(config)

    def band(p_dot_d):
        return controller.error_band(controller.moving_share(np.array(p_dot_d, float)))
    rest = 1e-4 / (2.0 * np.sqrt(3.0))
    assert band([0, 0, 0]) == pytest.approx(rest, rel=1e-12)
    assert np.sqrt(3.0) * band([0, 0, 0]) == pytest.approx(0.5e-4)
    half = [0.0, 0.6e-3, 0.8e-3]                          # |p_d'| = 1 mm/s = v_r / 2
    assert controller.moving_share(np.array(half)) == pytest.approx(0.5)
    assert band(half) == pytest.approx(rest + (1e-3 - rest) / 2, rel=1e-12)
    assert band([0.002, 0.0, 0.0]) == 1e-3
    assert band([0.0, 0.0, -0.5]) == 1e-3
    # a delta already inside the rest band is never widened
    _, narrow = started(config.with_values(delta=1e-5))
    assert narrow.error_band(narrow.moving_share(np.zeros(3))) == 1e-5
    # rest_speed 0 (paper.yaml): the paper's delta at every speed
    _, paper = started(PAPER)
    assert PAPER.rest_speed == 0.0
    assert paper.moving_share(np.zeros(3)) == 1.0
    assert paper.error_band(paper.moving_share(np.zeros(3))) == PAPER.delta


def test_the_self_motion_bound_winds_down_as_the_desired_point_comes_to_rest():
    # section 10's lambda = max(lambda, |g_z| / v_sm), v_sm scaled by the moving share
    config = load_config(config_path('controller'), {'self_motion_ramp': 0.0})
    system, controller = started(config)
    evaluation = system.evaluate(THETA0)
    g = controller.objective_gradient(evaluation)
    N = evaluation.N
    moving = controller._regularisation(N, g, 5.0, 1.0)
    half = controller._regularisation(N, g, 5.0, 0.5)
    at_rest = controller._regularisation(N, g, 5.0, 0.0)
    assert moving > config.qp_lambda                        # the bound acts here
    assert half == pytest.approx(2.0 * moving)             # half the bound: twice lambda
    assert at_rest >= moving * 1e5                          # no self-motion at rest
