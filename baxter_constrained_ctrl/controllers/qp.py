r"""
The linearised multiobjective QP, solved with OSQP every period (FORMULATION.md section 6).

Decision variables ``x = [z; s]``: the chain constraint (18) is eliminated by writing
``theta_dot = Z z`` with ``Z = blkdiag(N, I)``, ``N`` an orthonormal basis of
null(H J_C), so ``H J_C theta_dot = 0`` holds to rounding, not to the solver tolerance;
``s >= 0`` is the slack of the error bound (17). Since ``Z^T Z = I``:

.. math::
    \min_{z, s}\; \tfrac12 \lambda \|z\|^2 - T g^T Z z + \rho \|s\|^2,\quad
    g = \alpha \nabla w_M / s_M + (1 - \alpha) \nabla w_C^\mu / s_C

subject to ``-delta - s <= d - J_p T Z z <= delta + s`` (17) with
``d = p_d(t + T) - p(theta)``, ``max((theta^- - theta)/T, -v) <= Z z <=
min((theta^+ - theta)/T, v)`` (19, 20) and ``s >= 0``.
The problem is set up once; each period updates ``q``, ``l``, ``u`` and the values of
``A`` (fixed sparsity pattern, filled by the compiled `qp_period`) and warm-starts from
the previous solution.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .base import Command, Gains, objective_scales, singular_halt
from .closed_form import ClosedFormController, fallback_command
from .constraint_feedback import constraint_correction
from .fallback_hold import FallbackHold
from .limits import JointLimits
from .osqp_solver import INFINITY, PeriodicQP
from ..model._kernels import qp_period
from ..model.constrained_jacobian import Evaluation
from ..trajectory import Trajectory


@dataclass(frozen=True)
class QPSettings:
    """The QP's own settings (FORMULATION sections 6 and 10); units in the names."""

    speed_box: float = 1.0             # the search box on every joint speed [rad/s]
    qp_lambda: float = 1e-2            # regularisation lambda on |theta_dot|^2
    qp_rho: float = 1e12               # weight rho on the error-bound slack |s|^2
    scaling: str = 'normalized'        # raw | normalized: s_M, s_C
    max_iter: int = 4000               # OSQP iterations per solve
    eps: float = 1e-7                  # OSQP's absolute and relative tolerance
    self_motion_speed: float = 0.0     # v_sm of section 10 [rad/s]; 0 = unbounded
    self_motion_ramp_s: float = 0.0    # v_sm ramps in over this long from a start [s]
    time_limit_s: float = 0.0          # of one solve; 0 = none (offline)
    error_time_constant_s: float = 0.0     # (17) as a contraction of the error; 0 = paper
    goal_tolerance_m: float = 1e-4     # |e| at rest within this (doc/converge_at_rest.md) [m]
    rest_speed_m_s: float = 0.0        # |p_d'| below which (17) narrows; 0 = never (paper)
    rest_lookahead_s: float = 0.0      # ... or |p_d'| that much later, if smaller [s]
    fallback_hold_s: float = 0.0       # the fallback kept after a failure; 0 = one period


REST_BAND_SHARE = 0.5 / np.sqrt(3.0)
"""The band per axis at rest as a share of ``goal_tolerance``: its corner at half of it."""
MIN_SELF_MOTION_SPEED = 1e-6
"""The bound [rad/s] used while the ramp of ``self_motion_speed`` is at 0 (t = 0)."""
ANGLE_MARGIN_RAD = 1e-4
"""Distance [rad] inside the angle limits at which the QP's joint-angle bounds (19) sit."""


class QPController:
    """Paper eqs. 16-20 linearised at the current configuration, OSQP with warm start."""

    name = 'qp'
    needs_gradients = True
    gains: Gains

    def __init__(self, gains: Gains, dt_s: float, limits: JointLimits, settings: QPSettings,
                 *, k: int, m: int, singular_sigma_min_m: float,
                 constraint_kp: float = 0.0) -> None:
        """
        Set the problem up once for ``n`` joints, the chain constraint on joints 1..``k``.

        ``m`` is the constraint's number of rows (1 plane, 2 line, 3 point); ``limits``
        the arm's; ``dt_s`` the period T [s].
        """
        self.gains = gains
        self.settings = settings
        self.constraint_kp = constraint_kp
        self.self_motion_speed = settings.self_motion_speed
        self.self_motion_ramp_s = settings.self_motion_ramp_s
        self.qp_lambda = settings.qp_lambda
        self.dt_s = dt_s
        n = limits.n
        self.n, self.k, self.m = n, k, m
        self.speed_box = np.full(n, float(settings.speed_box))
        self.limits = limits.within_box(self.speed_box)     # what a command may reach
        # The QP's angle bounds sit ANGLE_MARGIN inside the limits, so that the solver's
        # tolerance cannot carry a joint past the real limit (checked again by limit()).
        inside = limits.inside(ANGLE_MARGIN_RAD)
        self._lower_inside, self._upper_inside = inside.lower, inside.upper
        self.scaling = settings.scaling
        self.singular_sigma_min_m = singular_sigma_min_m
        self.fallback = ClosedFormController(
            gains, dt_s, self.limits, singular_sigma_min_m=singular_sigma_min_m,
            constraint_kp=constraint_kp)
        self.scale_M = self.scale_C = 1.0
        self.trajectory: Trajectory | None = None
        self.fallbacks = 0
        self.cold_restarts = 0             # periods that needed a second, cold-started solve
        self.time_limit_s = settings.time_limit_s
        self.hold = FallbackHold(settings.fallback_hold_s, dt_s)
        self._setup(settings.qp_lambda, settings.qp_rho, settings.max_iter, settings.eps)

    def _setup(self, qp_lambda: float, qp_rho: float, max_iter: int, eps: float) -> None:
        n, k, m = self.n, self.k, self.m
        self.nz = n - m                               # dimension of z
        nx = self.nz + 3
        P = sp.diags(np.r_[np.full(self.nz, qp_lambda), np.full(3, 2.0 * qp_rho)]).tocsc()
        # Sparsity of A: rows 0-5 error bound (dense in z, +-I in s), rows 6..6+n-1 the
        # joint box Z z (N block dense, identity below), last 3 rows s >= 0.
        pattern = np.zeros((6 + n + 3, nx), dtype=bool)
        pattern[0:6, :self.nz] = True
        pattern[0:3, self.nz:] = np.eye(3, dtype=bool)
        pattern[3:6, self.nz:] = np.eye(3, dtype=bool)
        pattern[6:6 + k, :k - m] = True
        pattern[6 + k:6 + n, k - m:self.nz] = np.eye(n - k, dtype=bool)
        pattern[6 + n:, self.nz:] = np.eye(3, dtype=bool)
        A = sp.csc_matrix(pattern.astype(float))
        A.sort_indices()
        rows = A.indices
        cols = np.repeat(np.arange(nx), np.diff(A.indptr))
        self._A_index = (rows, cols)                  # value order OSQP expects (CSC)
        self._A_dense = np.zeros(pattern.shape)
        self._A_dense[0:3, self.nz:] = np.eye(3)
        self._A_dense[3:6, self.nz:] = -np.eye(3)
        self._A_dense[6 + k:6 + n, k - m:self.nz] = np.eye(n - k)
        self._A_dense[6 + n:, self.nz:] = np.eye(3)
        self._l = np.zeros(pattern.shape[0])
        self._u = np.zeros(pattern.shape[0])
        self._l[3:6], self._u[0:3] = -INFINITY, INFINITY
        self._u[6 + n:] = INFINITY
        self._q = np.zeros(nx)
        self._P_x = P.data.copy()                   # diagonal: lambda (z), 2 rho (s)
        self._lambda_now = qp_lambda
        self.solver = PeriodicQP(
            P, self._q, sp.csc_matrix(self._A_dense * pattern + pattern * 1e-3), self._l,
            self._u, time_limit_s=self.time_limit_s, verbose=False, warm_starting=True,
            polishing=False, eps_abs=eps, eps_rel=eps, max_iter=max_iter, scaling=10,
            adaptive_rho=True, check_termination=10)

    def start(self, evaluation: Evaluation, trajectory: Trajectory) -> None:
        """Track ``trajectory``; with ``normalized`` scaling fix ``s_M, s_C`` from this pose."""
        self.trajectory = trajectory
        self.fallback.start(evaluation, trajectory)
        self.hold.reset()
        # a new run: the last run's solution is no guide (OSQP failed to converge from it
        # after a restart at another pose)
        self.solver.warm_start(x=np.zeros(self.nz + 3), y=np.zeros(self._l.size))
        self.scale_M, self.scale_C = objective_scales(self.scaling, evaluation)

    def objective_gradient(self, evaluation: Evaluation) -> np.ndarray:
        """``g = alpha grad w_M / s_M + (1 - alpha) grad w_C^mu / s_C``, shape (n,)."""
        alpha = self.gains.alpha
        return (alpha / self.scale_M * evaluation.grad_w_M
                + (1.0 - alpha) / self.scale_C * evaluation.grad_w_C_damped)

    def compute(self, evaluation: Evaluation, t: float,
                previous: np.ndarray | None = None) -> Command:
        """
        Solve the period's QP; on failure use the saturated closed-form command.

        With an acceleration limit the joint box of (19, 20) is narrowed to ``previous
        -+ a T`` where the two overlap (where they do not, near an angle limit, the box
        wins: the arm must not cross it).
        """
        if self.trajectory is None:
            raise RuntimeError('start() must be called before compute()')
        halt = singular_halt(evaluation, self.singular_sigma_min_m)
        if halt is not None:
            return halt
        T, n, k, m, nz = self.dt_s, self.n, self.k, self.m, self.nz
        q = evaluation.q
        N = evaluation.N
        p_next, p_dot_next = self.trajectory.sample(t + T)
        d = p_next - evaluation.tool_position_m
        moving = self.moving_share(p_dot_next, t + T)
        delta = self.error_band(moving)
        g = self.objective_gradient(evaluation)
        lam = self._regularisation(N, g, t, moving)
        theta_dot_p = constraint_correction(evaluation, self.constraint_kp)
        if theta_dot_p is not None:
            # section 9: theta_dot = Z z + p, p = [theta_dot_p; 0]; the bounds move by -p
            # and the regulariser's lambda p^T Z z joins the linear term
            p = np.zeros(n)
            p[:k] = theta_dot_p
            d = d - evaluation.J_p @ p * T
            g = g - lam / T * p
        A_x, feasible = qp_period(
            evaluation.J_p, N, g, q, self._lower_inside,
            self._upper_inside, self.speed_box, T, d, delta, self._A_dense,
            *self._A_index, self._q, self._l, self._u)
        if theta_dot_p is not None:
            self._l[6:6 + n] -= p
            self._u[6:6 + n] -= p
            feasible = bool(np.all(self._l[6:6 + n] <= self._u[6:6 + n]))
        if not feasible:
            return self._fallback(evaluation, t, 'a joint is outside its angle range by more '
                                  'than one period at the speed box', previous)
        if self.settings.error_time_constant_s > 0.0:
            # (17) as a contraction: an error beyond delta shrinks by beta a period, it is
            # not asked to vanish in one (doc/error_bound.md)
            beta = np.exp(-T / self.settings.error_time_constant_s)
            e = self.trajectory.sample(t).position_m - evaluation.tool_position_m
            bound = np.maximum(delta, beta * np.abs(e))
            self._l[0:3] = d - bound
            self._u[3:6] = d + bound
        box = None
        change = self.limits.change_bounds(previous, T)
        if change is not None:
            box = self._l[6:6 + n].copy(), self._u[6:6 + n].copy()
            shift = p if theta_dot_p is not None else 0.0
            lo = np.maximum(box[0], change[0] - shift)
            hi = np.minimum(box[1], change[1] - shift)
            overlap = lo <= hi
            self._l[6:6 + n] = np.where(overlap, lo, box[0])
            self._u[6:6 + n] = np.where(overlap, hi, box[1])
        P_x = None
        if lam != self._lambda_now:
            self._lambda_now = lam
            self._P_x[:nz] = lam
            P_x = self._P_x
        result = self.solver.solve(self._q, self._l, self._u, A_x, P_x)
        if box is not None and not result.solved and not result.out_of_time:
            # the narrowed box can miss the chain constraint's subspace (it moves with the
            # pose and with b): solve in the speed and angle box; limit_change below then
            # moves towards that solution by a T at most
            self._l[6:6 + n], self._u[6:6 + n] = box
            result = self.solver.solve(self._q, self._l, self._u, A_x)
        if not result.solved and not result.out_of_time:
            # ADMM can stall from the last period's solution (seen in 1 of 4000 periods,
            # and after a restart at another pose); once more from a cold start. Not when
            # the time is up: the period would overrun (the live node, qp_time_limit)
            self.solver.warm_start(x=np.zeros(self.nz + 3), y=np.zeros(self._l.size))
            result = self.solver.solve(self._q, self._l, self._u, A_x)
            self.cold_restarts += 1
        if not result.solved:
            return self._fallback(evaluation, t, f'OSQP: {result.status}', previous)
        if not self.hold.use_solution():
            # after a failure the fallback goes on until the QP has solved a while
            # (FallbackHold): no alternation period by period
            return self._fallback(evaluation, t, self.hold.reason(), previous, failed=False)
        z = result.x[:nz]
        theta_dot = np.empty(n)
        theta_dot[:k] = N @ z[:k - m]
        theta_dot[k:] = z[k - m:]
        if theta_dot_p is not None:
            theta_dot += p
        # OSQP meets the box to its tolerance; one uniform factor makes it exact.
        return self.limits.limit(theta_dot, q, T, previous=previous)

    def moving_share(self, p_dot_d: np.ndarray, t_s: float | None = None) -> float:
        r"""
        Return how far the desired point is from rest, in [0, 1]: :math:`\min(1, v / v_r)`.

        ``v = min(|p_dot_d(t)|, |p_dot_d(t + t_L)|)`` with ``v_r`` the ``rest_speed`` and
        ``t_L`` the ``rest_lookahead`` (``t_s`` = ``t``, the instant of ``p_dot_d`` [m/s];
        None: no look-ahead). 1 with ``v_r = 0`` (the paper's QP: never at rest).
        """
        v_r = self.settings.rest_speed_m_s
        if v_r <= 0.0:
            return 1.0
        speed = float(np.linalg.norm(p_dot_d))
        lookahead = self.settings.rest_lookahead_s
        if t_s is not None and lookahead > 0.0:
            later = self.trajectory.sample(t_s + lookahead).velocity_m_s
            speed = min(speed, float(np.linalg.norm(later)))
        return min(1.0, speed / v_r)

    def error_band(self, moving: float) -> float:
        r"""
        Return the period's band ``delta_eff`` of (17) [m] for the `moving_share` ``m``.

        .. math::
            \delta_{eff} = \delta_r + (\delta - \delta_r)\, m,
            \quad \delta_r = \min(\delta, \epsilon_g / (2 \sqrt 3))

        with ``epsilon_g`` the ``goal_tolerance``: the paper's ``delta`` while the desired
        point moves at ``rest_speed`` or faster, narrowing linearly to a band whose corner
        lies at half the goal tolerance as it comes to rest (doc/converge_at_rest.md).
        """
        delta = self.gains.delta_m
        if moving >= 1.0:
            return delta
        rest = min(delta, REST_BAND_SHARE * self.settings.goal_tolerance_m)
        return rest + (delta - rest) * moving

    def _regularisation(self, N: np.ndarray, g: np.ndarray, t: float,
                        moving: float = 1.0) -> float:
        r"""
        Return the period's ``lambda``: :math:`\max(\lambda, \|g_z\|_2 / v_{sm}(t))` (sec. 10).

        ``g_z = T Z^T g`` is the objective's linear term in ``z``; the self-motion the
        objective alone asks for, ``g_z / lambda``, then never exceeds ``v_sm`` [rad/s]
        in 2-norm. ``v_sm(t) = v_sm min(1, t / t_ramp) m`` ramps the bound in over the
        first ``self_motion_ramp`` seconds of a run, so that an arm that lags does not get
        the full self-motion as a step from rest, and winds it down with the
        `moving_share` ``m`` as the desired point comes to rest: a held point is held by
        an arm at rest (doc/converge_at_rest.md). ``self_motion_speed = 0``: ``lambda``
        unchanged (the paper's QP).
        """
        if self.self_motion_speed <= 0.0:
            return self.qp_lambda
        v_sm = self.self_motion_speed * moving
        if self.self_motion_ramp_s > 0.0:
            v_sm *= min(1.0, max(t, 0.0) / self.self_motion_ramp_s)
        k = self.k
        g_z = self.dt_s * np.hypot(np.linalg.norm(N.T @ g[:k]), np.linalg.norm(g[k:]))
        return max(self.qp_lambda, float(g_z) / max(v_sm, MIN_SELF_MOTION_SPEED))

    def _fallback(self, evaluation: Evaluation, t: float, reason: str,
                  previous: np.ndarray | None, failed: bool = True) -> Command:
        if failed:
            self.hold.failed()
        self.fallbacks += 1
        self.fallback.gains = self.gains
        return fallback_command(self.fallback, evaluation, t, reason, previous)
