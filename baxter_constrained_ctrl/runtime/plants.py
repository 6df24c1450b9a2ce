"""
The stand-ins for Baxter's arm, by name: ``kinematic`` (`MockArm`) or ``dynamic`` (`DynamicArm`).

Both take velocity commands with ``command(theta_dot, now_s)``, integrate in fixed steps
with ``advance(now_s, step_s)``, and expose the arm's ``q``, ``velocity`` and ``effort``.
"""

from __future__ import annotations

import numpy as np

from .mock_arm import MockArm
from ..errors import InvalidParameter, shown
from ..interface import PLANTS
from ..model.kinematics import ArmModel


def build_plant(kind: str, arm: ArmModel, q: np.ndarray, command_timeout_s: float = 0.2,
                **dynamic_options):
    """Return the plant named ``kind`` at angles ``q`` [rad] (MuJoCo loaded only if asked)."""
    if kind == 'kinematic':
        return MockArm(arm, q, command_timeout_s)
    if kind == 'dynamic':
        from .dynamic_arm import DynamicArm
        return DynamicArm(arm, q, command_timeout_s, **dynamic_options)
    raise InvalidParameter(f'plant must be one of {", ".join(PLANTS)}, got {shown(kind)}')
