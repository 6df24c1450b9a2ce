r"""
One control period's computation, the same for the live loop, replay and the simulation.

.. math:: \hat\theta = \mathrm{clamp}\Big(\theta_m + \int_{t_a - \Delta t}^{t_a}
          \dot\theta_{cmd}\,dt\Big),\quad t_a = t_{clock} + \tau,\quad
          \dot\theta = \mathrm{controller}(\mathrm{evaluate}(\hat\theta), t + \tau)

(FORMULATION section 11): the measured pose ``theta_m`` is moved on by what was commanded
over the prediction lag ``Delta t`` before the instant ``t_a`` the command starts acting,
``tau`` the command latency (0 without delay compensation). The callers differ only in
where ``theta_m``, the clock and the lag come from: the live loop's joint states and wall
clock, a recording's joint states and its metrics, the simulated arm.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np

from .prediction import CommandHistory, predict
from ..controllers.base import Command, Controller
from ..controllers.limits import JointLimits
from ..model.chain_constraint import ConstraintAnchor
from ..model.constrained_jacobian import ConstrainedArm, Evaluation


class PeriodOutcome(NamedTuple):
    """What one period computed (SI units)."""

    q_hat: np.ndarray                  # the predicted pose [rad] (q_measured: no motion)
    evaluation: Evaluation             # at q_hat
    command: Command
    acting_s: float                    # when the command starts acting, history's clock [s]


def acting_latency_s(config) -> float:
    """Return ``tau``: ``command_latency`` with delay compensation, else 0 [s]."""
    return config.command_latency if config.delay_compensation else 0.0


def prediction_lag_s(config, state_age_s: float) -> float:
    """
    Return ``Delta t`` for a joint state ``state_age_s`` old [s] (section 11).

    The age (at most ``joint_state_timeout``) plus the command latency, with delay
    compensation; 0 without.
    """
    if not config.delay_compensation:
        return 0.0
    return min(state_age_s, config.joint_state_timeout) + config.command_latency


def compute_period(system: ConstrainedArm, controller: Controller, history: CommandHistory,
                   anchor: ConstraintAnchor | None, q_measured: np.ndarray, *,
                   clock_s: float, t_s: float, lag_s: float, latency_s: float,
                   tool_speed_cap_m_s: float | None = None) -> PeriodOutcome:
    """
    Return the command of the period that starts at ``clock_s`` (``t_s`` on the path).

    ``history`` holds what was commanded before, on the same clock as ``clock_s``: the
    prediction integrates it, and its newest command is the one this period's may differ
    from by at most the acceleration limit; the caller records this period's command in
    it once it is sent. ``tool_speed_cap_m_s``: `cap_tool_speed` (None: no cap). Raises
    `SingularConfiguration` where the predicted pose cannot be evaluated.
    """
    acting_s = clock_s + latency_s
    q_hat = predict(q_measured, history.displacement(acting_s - lag_s, acting_s), system.arm)
    evaluation = system.evaluate(q_hat, controller.needs_gradients, anchor)
    command = controller.compute(evaluation, t_s + latency_s, history.latest())
    if tool_speed_cap_m_s is not None:
        ending = predict(q_hat, command.theta_dot * controller.dt_s, system.arm)
        command = cap_tool_speed(command, (evaluation.J_p, system.tool_jacobian(ending)),
                                 q_hat, tool_speed_cap_m_s, controller.limits,
                                 controller.dt_s, history.latest())
    return PeriodOutcome(q_hat, evaluation, command, acting_s)


def cap_tool_speed(command: Command, jacobians: Sequence[np.ndarray], q: np.ndarray,
                   cap_m_s: float, limits: JointLimits, dt_s: float,
                   previous: np.ndarray | None) -> Command:
    r"""
    Return ``command`` with the tool's speed at most ``cap_m_s`` [m/s] (doc/tasks.md).

    .. math:: \dot\theta \leftarrow \dot\theta\,\min\big(1, v_{cap} /
              \max_i \|J_{p,i} \dot\theta\|\big)

    ``jacobians``: the tool's ``J_p`` (base frame, 3 x n) at the poses the command acts
    over, the period's first and last (``q`` [rad] the first), so that the tool keeps to
    the cap all through the period, not only where it begins. One factor on every joint:
    the direction is kept, and so are the chain constraint's rows (linear in
    ``theta_dot``); the joint limits and the acceleration bound are then applied again
    from ``previous``, as the controller applied them. The loop caps the tool at
    ``servo_max_speed`` while it follows streamed inputs: their desired point is never
    faster, but the tool moves with it plus the controller's correction of the error (the
    QP's, anywhere within its band: 36 % faster than the point, seen offline).
    """
    speed = max(float(np.linalg.norm(J @ command.theta_dot)) for J in jacobians)
    if speed <= cap_m_s:
        return command
    note = f'tool speed {speed:.3g} m/s capped at {cap_m_s:g} m/s'
    capped = limits.limit(command.theta_dot * (cap_m_s / speed), q, dt_s,
                          command.status, command.detail, previous=previous)
    return capped._replace(detail=f'{capped.detail}; {note}' if capped.detail else note)


__all__ = ['acting_latency_s', 'cap_tool_speed', 'compute_period', 'PeriodOutcome',
           'prediction_lag_s']
