"""The controllers, behind one contract: ``start(evaluation, trajectory)``, ``compute(ev, t)``."""

from .base import Command, Controller, Gains, Status
from .closed_form import ClosedFormController
from .qp import QPController

__all__ = ['ClosedFormController', 'Command', 'Controller', 'Gains', 'QPController', 'Status']
