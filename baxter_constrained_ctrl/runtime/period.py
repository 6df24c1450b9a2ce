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

from typing import NamedTuple

import numpy as np

from .prediction import CommandHistory, predict
from ..controllers.base import Command, Controller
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
                   clock_s: float, t_s: float, lag_s: float,
                   latency_s: float) -> PeriodOutcome:
    """
    Return the command of the period that starts at ``clock_s`` (``t_s`` on the path).

    ``history`` holds what was commanded before, on the same clock as ``clock_s``: the
    prediction integrates it, and its newest command is the one this period's may differ
    from by at most the acceleration limit; the caller records this period's command in
    it once it is sent. Raises `SingularConfiguration` where the predicted pose cannot be
    evaluated.
    """
    acting_s = clock_s + latency_s
    q_hat = predict(q_measured, history.displacement(acting_s - lag_s, acting_s), system.arm)
    evaluation = system.evaluate(q_hat, controller.needs_gradients, anchor)
    command = controller.compute(evaluation, t_s + latency_s, history.latest())
    return PeriodOutcome(q_hat, evaluation, command, acting_s)


__all__ = ['acting_latency_s', 'compute_period', 'PeriodOutcome', 'prediction_lag_s']
