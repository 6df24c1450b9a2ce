r"""
The paper's nonlinear problem (eqs. 16-20) solved with SciPy's SLSQP: offline reference.

Same decision variables as the QP, ``x = [theta_dot (n); s (3)]``, but ``w_M``, ``w_C^mu``,
the predicted error and the chain constraint are evaluated at ``theta + theta_dot T``
(FORMULATION.md section 7):

.. math::
    \min \tfrac12 \lambda \|\dot\theta\|^2 - \alpha w_M(\theta') / s_M
    - (1 - \alpha) w_C^\mu(\theta') / s_C + \rho \|s\|^2,\quad
    \theta' = \theta + \dot\theta T

subject to ``|p_d(t + T) - p(theta')| <= delta + s``, ``H J_C(theta') theta_dot = 0``,
the angle and speed boxes and ``s >= 0``. It is the speed baseline of `baxter_ctrl bench`.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from .base import Command, Gains, objective_scales, Status
from .closed_form import ClosedFormController, fallback_command
from .limits import JointLimits
from ..errors import SingularConfiguration
from ..model.constrained_jacobian import ConstrainedArm, CONSTRAINT_POINT, Evaluation
from ..trajectory import Trajectory


class SQPController:
    """SLSQP on the unlinearised problem; one kinematic evaluation per distinct iterate."""

    name = 'sqp'
    needs_gradients = False      # it evaluates its own iterates, with gradients
    gains: Gains

    def __init__(self, gains: Gains, dt_s: float, system: ConstrainedArm, *, speed_box: float,
                 qp_lambda: float, qp_rho: float, scaling: str,
                 singular_sigma_min_m: float, max_iter: int = 100) -> None:
        self.gains = gains
        self.dt_s = dt_s
        self.system = system
        arm = system.arm
        self.n = arm.n
        self.limits = JointLimits.of_arm(arm).within_box(float(speed_box))
        self.qp_lambda, self.qp_rho = qp_lambda, qp_rho
        self.scaling = scaling
        self.singular_sigma_min_m = singular_sigma_min_m
        self.max_iter = max_iter
        self.scale_M = self.scale_C = 1.0
        self.trajectory: Trajectory | None = None
        self.fallbacks = 0
        self._previous = np.zeros(arm.n + 3)
        self.fallback = ClosedFormController(gains, dt_s, self.limits,
                                             singular_sigma_min_m=singular_sigma_min_m)

    def start(self, evaluation: Evaluation, trajectory: Trajectory) -> None:
        """Track ``trajectory``; with ``normalized`` scaling fix ``s_M, s_C`` from this pose."""
        self.trajectory = trajectory
        self.fallback.start(evaluation, trajectory)
        self.scale_M, self.scale_C = objective_scales(self.scaling, evaluation)

    def chain_jacobian(self, moved: Evaluation, theta_dot: np.ndarray) -> np.ndarray:
        r"""
        Return the derivative of the chain constraint w.r.t. ``theta_dot``, shape (m, n).

        .. math:: \frac{\partial}{\partial \dot\theta} H J_C(\theta') \dot\theta
                  = [H J_C(\theta'), 0] + T\, H \frac{\partial J_C}{\partial \theta_i}
                  (\theta')\, \dot\theta_{1..k}\ \text{(column } i)

        with ``moved`` the evaluation at ``theta' = theta + theta_dot T``. Without the
        second term SLSQP's line search failed in most periods.
        """
        k, H = self.system.constraint.k, self.system.constraint.H
        state = self.system.arm.compute(moved.q, hessians=True)
        dJ = state.frame_hessian(CONSTRAINT_POINT)[:3, :k, :]       # (3, k, n)
        return moved.constraint_jacobian + self.dt_s * np.einsum(
            'ma,aki,k->mi', H, dJ, np.asarray(theta_dot)[:k])

    def compute(self, evaluation: Evaluation, t: float,
                previous: np.ndarray | None = None) -> Command:
        """
        Solve the period's nonlinear problem with SLSQP (warm-started from the last one).

        The offline reference solves the paper's problem as it stands: ``previous`` is
        not used (no acceleration limit).
        """
        if self.trajectory is None:
            raise RuntimeError('start() must be called before compute()')
        n, T = self.n, self.dt_s
        q = np.array(evaluation.q)
        p_next = self.trajectory.sample(t + T).position_m
        alpha, delta = self.gains.alpha, self.gains.delta_m
        cache: dict[bytes, Evaluation] = {}

        def at(x: np.ndarray) -> Evaluation:
            key = x[:n].tobytes()
            if key not in cache:
                cache[key] = self.system.evaluate(q + x[:n] * T)
            return cache[key]

        def objective(x):
            ev = at(x)
            value = (0.5 * self.qp_lambda * x[:n] @ x[:n] - alpha * ev.w_M / self.scale_M
                     - (1 - alpha) * ev.w_C_damped / self.scale_C
                     + self.qp_rho * x[n:] @ x[n:])
            grad = np.r_[self.qp_lambda * x[:n]
                         - T * (alpha * ev.grad_w_M / self.scale_M
                                + (1 - alpha) * ev.grad_w_C_damped / self.scale_C),
                         2 * self.qp_rho * x[n:]]
            return value, grad

        def error_bound(x):
            e = p_next - at(x).tool_position_m
            return np.r_[delta + x[n:] - e, delta + x[n:] + e]

        def error_bound_jac(x):
            JpT = at(x).J_p * T
            return np.block([[JpT, np.eye(3)], [-JpT, np.eye(3)]])

        def chain(x):
            return at(x).constraint_velocity(x[:n])

        def chain_jac(x):
            J = self.chain_jacobian(at(x), x[:n])
            return np.hstack((J, np.zeros((J.shape[0], 3))))

        lo, hi = self.limits.velocity_bounds(q, T)
        bounds = list(zip(lo, hi)) + [(0.0, None)] * 3
        x0 = np.clip(self._previous, [b[0] for b in bounds],
                     [np.inf if b[1] is None else b[1] for b in bounds])
        try:
            result = minimize(objective, x0, jac=True, method='SLSQP', bounds=bounds,
                              constraints=[{'type': 'ineq', 'fun': error_bound,
                                            'jac': error_bound_jac},
                                           {'type': 'eq', 'fun': chain, 'jac': chain_jac}],
                              options={'maxiter': self.max_iter, 'ftol': 1e-10})
        except SingularConfiguration as exc:
            return Command(np.zeros(n), Status.SINGULAR, str(exc))
        if not result.success:
            # Same rule as the QP (section 6): the saturated closed-form command.
            self.fallbacks += 1
            self.fallback.gains = self.gains
            return fallback_command(self.fallback, evaluation, t, f'SLSQP: {result.message}')
        self._previous = result.x
        return self.limits.limit(result.x[:n], q, T)
