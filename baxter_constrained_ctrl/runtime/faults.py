"""
The live loop's modes and degraded states, by the names /diagnostics carries.

`command_faults` reads what a computed command says about itself (a QP fallback, a
scaling, a singular halt, a joint near its limit).
"""

from __future__ import annotations

from enum import StrEnum
from typing import NamedTuple, Sequence

import numpy as np

from ..controllers.base import Command, Status
from ..model.constrained_jacobian import Evaluation
from ..model.kinematics import ArmModel

NEAR_LIMIT_RAD = 0.05
"""A joint closer than this to an angle limit is reported as near_joint_limit."""


class Mode(StrEnum):
    """What the loop is doing (published as /diagnostics' ``mode``)."""

    IDLE = 'idle'                    # zero command; waits for ~/start (or a first autostart)
    TRACKING = 'tracking'            # following the trajectory
    PAUSED = 'paused'                # halted mid-task, its clock stopped; resumes by itself
    DONE = 'done'                    # the trajectory has ended; zero command


class FaultName(StrEnum):
    """Every degraded state the loop reports, by the name /diagnostics carries."""

    STALE_INPUT = 'stale_input'              # no joint state for joint_state_timeout
    INVALID_INPUT = 'invalid_input'          # a joint state refused (and why)
    START_FAILED = 'start_failed'            # autostart could not start (and why)
    ROBOT_DISABLED = 'robot_disabled'        # the robot is not enabled / e-stopped
    OTHER_COMMANDER = 'other_commander'      # another node publishes on our command topic
    QP_FALLBACK = 'qp_fallback'              # the QP failed: saturated closed form used
    SPEED_SCALED = 'speed_scaled'            # the command was scaled into the speed limits
    NEAR_JOINT_LIMIT = 'near_joint_limit'    # a joint near (or scaled at) an angle limit
    NEAR_SINGULARITY = 'near_singularity'    # J_C or J_er near singular: halted
    CLOCK_OFFSET = 'clock_offset'            # a stamp too far from the node's clock
    MULTIPLE_JOINT_STATE_PUBLISHERS = 'multiple_joint_state_publishers'   # not one robot
    OVERLOADED = 'overloaded'                # over 1 % of the periods overran lately

    @property
    def is_error(self) -> bool:
        """Whether the fault stops the arm for a reason outside the controller (error level)."""
        return self in ERROR_FAULTS


ERROR_FAULTS = frozenset({FaultName.STALE_INPUT, FaultName.INVALID_INPUT,
                          FaultName.ROBOT_DISABLED, FaultName.START_FAILED,
                          FaultName.OTHER_COMMANDER, FaultName.CLOCK_OFFSET,
                          FaultName.MULTIPLE_JOINT_STATE_PUBLISHERS})
"""Faults reported at error level in /diagnostics; the others are warnings."""


class Fault(NamedTuple):
    """A degraded state by name, with the reason."""

    name: FaultName
    message: str


def command_faults(command: Command, evaluation: Evaluation, arm: ArmModel,
                   joints: Sequence[str]) -> list[Fault]:
    """Return the faults a computed ``command`` reports at the pose of ``evaluation``."""
    faults = []
    if command.status is Status.FALLBACK:
        faults.append(Fault(FaultName.QP_FALLBACK, command.detail))
    elif command.status is Status.SPEED_SCALED:
        faults.append(Fault(FaultName.SPEED_SCALED, command.detail))
    elif command.status is Status.SINGULAR:
        faults.append(Fault(FaultName.NEAR_SINGULARITY, command.detail))
    room = np.minimum(evaluation.q - arm.lower_limits_rad, arm.upper_limits_rad - evaluation.q)
    near = [joints[i] for i in np.flatnonzero(room < NEAR_LIMIT_RAD)]
    if near or command.status is Status.LIMIT_SCALED:
        detail = command.detail if command.status is Status.LIMIT_SCALED else ''
        faults.append(Fault(FaultName.NEAR_JOINT_LIMIT, '; '.join(filter(None, [
            detail, f'within {NEAR_LIMIT_RAD} rad of a limit: {near}' if near else '']))))
    return faults


__all__ = ['command_faults', 'ERROR_FAULTS', 'Fault', 'FaultName', 'Mode', 'NEAR_LIMIT_RAD']
