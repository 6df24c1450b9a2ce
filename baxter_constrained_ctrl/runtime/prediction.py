r"""
Section 11: compute for where the arm will be when the command acts.

.. math:: \hat\theta = \mathrm{clamp}\Big(\theta_m + \int_{t_m}^{t_{now} + \tau_{cmd}}
          \dot\theta_{cmd}(t)\, dt,\ \theta^-, \theta^+\Big)

``theta_dot_cmd(t)`` is the command the arm executes at ``t``: each command acts from its
period's start plus ``command_latency`` until the next one does. While the joint state is
younger than a period, only the last command acts over the interval, and the integral is
FORMULATION's ``theta_dot_last (t_now - t_m + command_latency)``. A state older than a
period (joint states at 100 Hz, control at 500 Hz; a skipped period) has seen several
commands act since; moving it on by the last one alone mispredicted by the difference of
the commands times the age, and the one-period error bound of the QP then corrected that
misprediction within one period.
"""

from __future__ import annotations

import math

import numpy as np


class CommandHistory:
    """The commands of the last periods, each with the instant [s] it starts acting."""

    @classmethod
    def for_config(cls, config) -> 'CommandHistory':
        """
        Return one that holds every command that may still act on the oldest state.

        The loop accepts a state up to ``joint_state_timeout`` old and predicts over its age
        plus ``command_latency``: that many periods, and a few more.
        """
        return cls(len(config.joints), 4 + math.ceil(
            (config.joint_state_timeout + config.command_latency) * config.rate_hz))

    def __init__(self, n: int, capacity: int) -> None:
        self._t = np.full(capacity, -math.inf)
        self._theta_dot = np.zeros((capacity, n))
        self._newest = -1
        self._count = 0

    def record(self, t_s: float, theta_dot: np.ndarray | None) -> None:
        """Record that the arm executes ``theta_dot`` [rad/s] from ``t_s`` on (None: at rest)."""
        self._newest = (self._newest + 1) % self._t.size
        self._t[self._newest] = t_s
        if theta_dot is None:
            self._theta_dot[self._newest] = 0.0
        else:
            self._theta_dot[self._newest] = theta_dot
        self._count = min(self._count + 1, self._t.size)

    def latest(self) -> np.ndarray | None:
        """Return the newest command [rad/s] (zeros after a halt), None before any."""
        return None if self._count == 0 else self._theta_dot[self._newest].copy()

    def displacement(self, t_from: float, t_to: float) -> np.ndarray | None:
        r"""
        Return :math:`\int_{t_from}^{t_to} \dot\theta_{cmd}\,dt` [rad], None if it is zero.

        Before the oldest command kept the arm counts as at rest (the start of the run).
        """
        total = None
        end = t_to
        index = self._newest
        for _ in range(self._count):
            if end <= t_from:
                break
            start = max(self._t[index], t_from)
            if end > start:
                part = self._theta_dot[index] * (end - start)
                total = part if total is None else total + part
            end = min(end, self._t[index])
            index = (index - 1) % self._t.size
        return total


def predict(q_m: np.ndarray, displacement: np.ndarray | None, arm) -> np.ndarray:
    """
    Return ``q_m + displacement`` clamped to the joint limits [rad] (section 11).

    ``displacement`` is `CommandHistory.displacement` over the state's age plus the
    command latency; None (nothing commanded since) returns ``q_m`` itself.
    """
    if displacement is None:
        return q_m
    return np.clip(q_m + displacement, arm.lower_limits_rad, arm.upper_limits_rad)
