"""The controllers, behind one contract: ``start(evaluation, trajectory)``, ``compute(ev, t)``."""

from .base import Command, Controller, Gains, Status
from .closed_form import ClosedFormController
from .fallback_hold import FallbackHold
from .limits import JointLimits
from .qp import QPController, QPSettings

__all__ = ['ClosedFormController', 'Command', 'Controller', 'FallbackHold', 'Gains',
           'JointLimits', 'QPController', 'QPSettings', 'Status']
