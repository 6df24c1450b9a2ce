"""
The contract every controller implements, and what it returns.

``start(evaluation, trajectory)`` once when tracking begins (from the measured pose),
then ``compute(evaluation, t, previous) -> Command`` every period with the configuration's
`Evaluation` (computed once by the caller), the time ``t`` [s] since the start and the
command of the period before (``previous`` [rad/s], zeros after a halt; None: unknown,
no acceleration limit).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Any, NamedTuple, Protocol

import numpy as np

from ..model.constrained_jacobian import Evaluation
from ..trajectory import Trajectory


class Status(str, Enum):
    """What happened when a command was computed."""

    SOLVED = 'solved'                # the controller's own solution, unmodified
    SPEED_SCALED = 'speed_scaled'    # scaled down to the speed limits (direction kept)
    LIMIT_SCALED = 'limit_scaled'    # scaled down so no joint crosses its angle limit
    FALLBACK = 'fallback'            # QP not solved: saturated closed-form command used
    ACCELERATION_LIMITED = 'acceleration_limited'   # moved towards it by a T per joint only
    SINGULAR = 'singular'            # J_C or J_er near singular: zero command


class Command(NamedTuple):
    """Joint velocities [rad/s], shape (7,), with the status and a human-readable detail."""

    theta_dot: np.ndarray
    status: Status
    detail: str = ''


@dataclass(frozen=True)
class Gains:
    """The settings a controller reads every period (may change while running)."""

    kp: float = 10.0                   # K_p [1/s]
    alpha: float = 0.5                 # QP weight in [0, 1]
    delta_m: float = 1e-3              # QP error bound [m]


class Controller(Protocol):
    """A controller of the package (closed-form, QP, SLSQP reference)."""

    name: str
    gains: Gains
    needs_gradients: bool        # whether compute() reads the evaluation's gradients
    limits: Any                  # its JointLimits (limits.py imports this module)
    dt_s: float                  # the period T [s]

    def start(self, evaluation: Evaluation, trajectory: Trajectory) -> None:
        """Begin tracking ``trajectory`` from the configuration of ``evaluation``."""

    def compute(self, evaluation: Evaluation, t: float,
                previous: np.ndarray | None = None) -> Command:
        """Return the joint velocities for the period starting at ``t`` [s]."""


def singular_halt(evaluation: Evaluation, sigma_min_m: float) -> Command | None:
    """Return the zero command where ``J_C`` or ``J_er`` is too near singular, else None."""
    smallest = min(evaluation.sigma_J_C[-1], evaluation.sigma_J_er[-1])
    if smallest >= sigma_min_m:
        return None
    return Command(np.zeros(evaluation.q.size), Status.SINGULAR,
                   f'smallest singular value of J_C / J_er {smallest:.3g} m < '
                   f'{sigma_min_m:g} m')


def objective_scales(scaling: str, evaluation: Evaluation) -> tuple[float, float]:
    """Return ``(s_M, s_C)`` of section 6: 1, 1 (raw) or w_M, w_C^mu at this pose."""
    if scaling == 'normalized':
        return max(evaluation.w_M, 1e-12), max(evaluation.w_C_damped, 1e-12)
    return 1.0, 1.0
