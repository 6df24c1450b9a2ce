r"""
The closed-form constrained-Jacobian controller (FORMULATION.md section 5, paper eqs. 1-8).

.. math::
    u_c = R_E^T (K_p e + \dot p_d), \quad [u; \dot\theta_{k+1..n}] = J_{er}^+ u_c,
    \quad \dot\theta_{1..k} = M u

(eq. 8; with the world anchor of section 9, ``u_c - J_E1 theta_dot_p`` in place of
``u_c`` and ``theta_dot_p`` added to joints 1..k, `constraint_correction`),

then the whole vector is scaled down by one factor if a joint would exceed its speed
limit or cross its angle limit within the period, and, with an acceleration limit, moved
from the command before by at most ``a T`` per joint (`JointLimits.limit_change`).
"""

from __future__ import annotations


import numpy as np

from .base import Command, Gains, singular_halt, Status
from .constraint_feedback import constraint_correction
from .limits import JointLimits
from ..model._kernels import closed_form_velocity
from ..model.constrained_jacobian import Evaluation
from ..trajectory import Trajectory


class ClosedFormController:
    """Paper eq. 8 with the constrained Jacobian ``J_er`` and the null-space map ``M``."""

    name = 'closed_form'
    needs_gradients = False
    gains: Gains

    def __init__(self, gains: Gains, dt_s: float, limits: JointLimits, *,
                 singular_sigma_min_m: float, constraint_kp: float = 0.0) -> None:
        """``limits``: what every command is scaled into; ``dt_s`` the period T [s]."""
        self.gains = gains
        self.constraint_kp = constraint_kp
        self.dt_s = dt_s
        self.limits = limits
        self.singular_sigma_min_m = singular_sigma_min_m
        self.trajectory: Trajectory | None = None

    def start(self, evaluation: Evaluation, trajectory: Trajectory) -> None:
        """Track ``trajectory`` from now on."""
        self.trajectory = trajectory

    def raw_command(self, evaluation: Evaluation, t: float) -> Command:
        """Return eq. 8's command before any limit scaling (zero if singular)."""
        if self.trajectory is None:
            raise RuntimeError('start() must be called before compute()')
        halt = singular_halt(evaluation, self.singular_sigma_min_m)
        if halt is not None:
            return halt
        p_d, p_d_dot = self.trajectory.sample(t)
        theta_dot_p = constraint_correction(evaluation, self.constraint_kp)
        if theta_dot_p is not None:
            # section 9: J_er^+ (u_c - J_E1 theta_dot_p), with R_E J_E1 = J_p[:, :k]
            k = theta_dot_p.size
            p_d_dot = p_d_dot - evaluation.J_p[:, :k] @ theta_dot_p
        theta_dot = closed_form_velocity(p_d, p_d_dot, evaluation.tool_position_m,
                                         evaluation.tool_rotation, evaluation.J_er,
                                         evaluation.M, float(self.gains.kp))
        if theta_dot_p is not None:
            theta_dot[:k] += theta_dot_p
        return Command(theta_dot, Status.SOLVED)

    def compute(self, evaluation: Evaluation, t: float,
                previous: np.ndarray | None = None) -> Command:
        """Return eq. 8's command, scaled into the limits, at most ``a T`` from ``previous``."""
        command = self.raw_command(evaluation, t)
        if command.status is not Status.SOLVED:
            return command
        return self.limits.limit(command.theta_dot, evaluation.q, self.dt_s, previous=previous)


def fallback_command(fallback: 'ClosedFormController', evaluation: Evaluation, t: float,
                     reason: str, previous: np.ndarray | None = None) -> Command:
    """Section 6's rule when a solver fails: the closed-form command, saturated to its box."""
    command = fallback.raw_command(evaluation, t)
    if command.status is Status.SINGULAR:
        return command
    return fallback.limits.limit(command.theta_dot, evaluation.q, fallback.dt_s,
                                 Status.FALLBACK, reason, previous)
