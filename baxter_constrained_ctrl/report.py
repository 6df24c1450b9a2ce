"""
What a simulated run reports: `RunReport` (the summary) and `StepRecord` (one period).

Low in the house: the offline simulation fills them, the bag tools write them as a bag.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Iterable

import numpy as np
import numpy.typing as npt

from .stats import distribution

LIMIT_TOL = 1e-9
"""A joint counts as outside a limit beyond this [rad, rad/s]."""


@dataclass
class StepRecord:
    """One control period of a run (SI units: s, rad, rad/s, m, m/s)."""

    t: float
    q: np.ndarray
    theta_dot: np.ndarray
    p_d: np.ndarray
    p: np.ndarray
    w_M: float
    w_C: float
    constraint_velocity: float
    status: str
    step_time_s: float
    detail: str = ''


@dataclass
class RunReport:
    """The summary `baxter_ctrl simulate` prints as JSON."""

    controller: str
    alpha: float
    scaling: str
    constrained_jacobian: str
    dt_s: float
    steps: int
    W_M: float
    W_C: float
    max_abs_error_mm: float
    max_constraint_velocity_mm_s: float
    joint_limit_violations: int
    speed_limit_violations: int
    fallbacks: int
    singular_steps: int
    scaled_steps: int
    step_time_ms: dict
    plant: str = 'synchronous'
    max_abs_error_after_settle_mm: float = 0.0
    rms_error_mm: float = 0.0
    max_constraint_error_mm: float = 0.0
    max_actual_constraint_velocity_mm_s: float = 0.0
    speed_box_fraction: float = 0.0
    speed_box_fraction_after_settle: float = 0.0
    fallback_switches: int = 0
    """Chatter: periods whose status (solved or fallback) differs from the one before."""
    tracking_lost: str = ''
    """Why the arm stopped following the path before its end ('' if it never did)."""
    records: list[StepRecord] = field(default_factory=list, repr=False)

    def summary(self) -> dict:
        """Return the report without the per-step records (JSON-ready)."""
        out = asdict(self)
        out.pop('records')
        return out


def fallback_switches(fell_back: Iterable[bool]) -> int:
    """
    Return the chatter of a run: the switches between solving and falling back.

    ``fell_back``: per period in order, whether its command was a fallback (the QP
    unsolved, `Status.FALLBACK`). The count is the number of periods whose flag differs
    from the previous period's: 0 for a run that never fell back or always did, 2 for one
    fallback episode in the middle of a run.
    """
    flags = np.asarray(list(fell_back), dtype=bool)
    return int(np.count_nonzero(flags[1:] != flags[:-1]))


def step_time_summary(step_times_s: npt.ArrayLike) -> dict[str, float]:
    """Return the median, p99 and max of step times [s], in ms."""
    return distribution(step_times_s, 1e3)


__all__ = ['fallback_switches', 'LIMIT_TOL', 'RunReport', 'step_time_summary', 'StepRecord']
