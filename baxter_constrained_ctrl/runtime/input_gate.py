"""
The live loop's input gate: which joint state the next period may use, and how old it is.

A joint state is kept only if it names every arm joint once, with finite angles within
the limits (less `ANGLE_INPUT_TOL_RAD`), and its stamp does not go backwards; otherwise it
is refused with the reason (fault ``invalid_input``) and the last good one stays; one
stamped further than ``max_clock_offset`` from the loop's clock, in the past or in the
future, is refused with fault ``clock_offset`` (it never becomes the newest stamp, so a
state from the future cannot lock the gate). A kept state older than
``joint_state_timeout`` is stale.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Sequence

import numpy as np

from .faults import Fault, FaultName
from ..model.kinematics import ArmModel

ANGLE_INPUT_TOL_RAD = 0.05
"""Measured angles further than this outside the limits are treated as invalid input."""


@dataclass(frozen=True)
class JointInput:
    """A kept joint state: the arm's angles and when it was there."""

    q: np.ndarray                      # (n,) [rad], in the loop's joint order
    stamp_ns: int                      # the message's header stamp [ns]
    received_s: float                  # when it arrived, on the loop's clock [s]
    measured_s: float                  # when the arm was at q, on the loop's clock [s]


class InputGate:
    """The latest valid joint state of the arm's ``joints``, and the refusal of the last one."""

    def __init__(self, joints: Sequence[str], arm: ArmModel, timeout_s: float,
                 max_clock_offset_s: float = math.inf) -> None:
        self.joints = tuple(joints)
        self.arm = arm
        self.timeout_s = timeout_s
        self.max_clock_offset_s = max_clock_offset_s
        self.latest: JointInput | None = None
        self.fault: Fault | None = None            # why the last joint state was refused
        self._last_stamp_ns: int | None = None

    def on_joint_state(self, names: Sequence[str], positions: Sequence[float],
                       stamp_ns: int, now_s: float,
                       measured_s: float | None = None) -> Fault | None:
        """
        Check and keep a joint state (header stamp [ns]); return the fault if refused.

        ``now_s`` is when it arrived, ``measured_s`` when the arm was there by its stamp
        (both on the loop's clock [s]; default: ``now_s``, an input without transport
        delay).
        """
        measured_s = now_s if measured_s is None else measured_s
        offset_s = now_s - measured_s
        if not abs(offset_s) <= self.max_clock_offset_s:
            side = 'past' if offset_s > 0 else 'future'
            self.fault = Fault(FaultName.CLOCK_OFFSET, (
                f"joint state stamped {abs(offset_s):.3f} s in the {side} of this node's "
                f'clock (more than max_clock_offset {self.max_clock_offset_s:g} s): the '
                "robot's and this computer's clocks disagree (synchronise them, NTP), or "
                'the state is that old'))
            return self.fault
        self.fault, q = self._check(list(names), positions, stamp_ns)
        if self.fault is None:
            self.latest = JointInput(q, stamp_ns, now_s, min(measured_s, now_s))
            self._last_stamp_ns = stamp_ns
        return self.fault

    def age_s(self, now_s: float) -> float:
        """Return how long ago the latest state arrived [s] (inf if none did)."""
        return math.inf if self.latest is None else now_s - self.latest.received_s

    def is_stale(self, now_s: float) -> bool:
        """Whether no valid state arrived within the timeout."""
        return self.age_s(now_s) > self.timeout_s

    def stale_fault(self, now_s: float) -> Fault | None:
        """Return the ``stale_input`` fault at ``now_s``, or None while the input is fresh."""
        if not self.is_stale(now_s):
            return None
        return Fault(FaultName.STALE_INPUT, f'no joint state for {self.age_s(now_s):.3f} s '
                     f'(> {self.timeout_s:g} s)')

    def _check(self, names: list[str], positions: Sequence[float],
               stamp_ns: int) -> tuple[Fault | None, np.ndarray | None]:
        """Return (the fault, None) for a refused state, else (None, arm angles [rad])."""
        def bad(why: str) -> tuple[Fault, None]:
            return Fault(FaultName.INVALID_INPUT, why), None
        if len(names) == 0:
            return bad('empty joint state')
        if len(names) != len(positions):
            return bad(f'{len(names)} names but {len(positions)} positions')
        if len(set(names)) != len(names):
            duplicated = sorted({n for n in names if names.count(n) > 1})
            return bad(f'duplicate joint names {duplicated}')
        missing = [j for j in self.joints if j not in names]
        if missing:
            return bad(f'missing arm joints {missing}')
        index = {name: i for i, name in enumerate(names)}
        q = np.array([positions[index[j]] for j in self.joints], dtype=float)
        if not np.all(np.isfinite(q)):
            return bad(f'non-finite arm joint position {q.tolist()}')
        outside = (q < self.arm.lower_limits_rad - ANGLE_INPUT_TOL_RAD) | (
            q > self.arm.upper_limits_rad + ANGLE_INPUT_TOL_RAD)
        if np.any(outside):
            which = [self.joints[i] for i in np.flatnonzero(outside)]
            return bad(f'positions outside the joint limits: {which}')
        if self._last_stamp_ns is not None and stamp_ns < self._last_stamp_ns:
            return bad('timestamp went backwards by '
                       f'{(self._last_stamp_ns - stamp_ns) * 1e-9:.6f} s')
        return None, q


__all__ = ['ANGLE_INPUT_TOL_RAD', 'InputGate', 'JointInput']
