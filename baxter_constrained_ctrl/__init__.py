"""
Constrained-chain trajectory tracking with two manipulability indices for Baxter's arm.

The numerical core (no rclpy) is re-exported here; the ROS 2 nodes live in ``nodes``.
Each name is imported when first used (PEP 562), so that starting a node or the command
line does not load the whole core before it can answer Ctrl-C or ``--help``.
"""

from importlib import import_module

_EXPORTS = {
    '.controllers': ('ClosedFormController', 'Command', 'QPController', 'Status'),
    '.errors': ('BagError', 'BaxterCtrlError', 'InvalidConstraint', 'InvalidInput',
                'InvalidParameter', 'ModelError', 'SingularConfiguration', 'StaleStateError'),
    '.factory': ('build_constrained_arm', 'build_controller', 'build_trajectory'),
    '.model.chain_constraint': ('ChainConstraint',),
    '.model.constrained_jacobian': ('ConstrainedArm', 'Evaluation'),
    '.model.kinematics': ('ARM_JOINTS', 'ArmModel', 'KinematicState', 'PointFrame'),
    '.offline.simulation': ('RunReport', 'simulate'),
    '.params': ('ControllerConfig', 'load_config', 'PAPER_THETA0'),
    '.trajectory': ('Figure8', 'Hold', 'Waypoints'),
}
_MODULE_OF = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = sorted(_MODULE_OF, key=str.lower)


def __getattr__(name: str):
    """Import a public name of the core on first use."""
    if name not in _MODULE_OF:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    value = getattr(import_module(_MODULE_OF[name], __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """List the module's names and the public names of the core."""
    return sorted(set(globals()) | set(__all__))
