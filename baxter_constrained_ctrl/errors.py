"""Exception types of the package: every error it raises derives from `BaxterCtrlError`."""


class BaxterCtrlError(Exception):
    """Base of every error this package raises on purpose."""


class ModelError(BaxterCtrlError):
    """The robot description or a frame request is wrong (unknown link, bad URDF)."""


class StaleStateError(BaxterCtrlError):
    """A `KinematicState` was read after its model evaluated another configuration."""


class InvalidConstraint(BaxterCtrlError):
    """A chain-constraint description is malformed (link, offset, k or H)."""


class InvalidParameter(BaxterCtrlError):
    """A configuration value is unknown, of the wrong type or out of range."""


class InvalidInput(BaxterCtrlError):
    """A joint configuration or trajectory input is not usable (NaN, wrong shape, out of range)."""


class SingularConfiguration(BaxterCtrlError):
    """`J_C` or `J_er` is rank deficient: the constrained Jacobian is not defined here."""


class BagError(BaxterCtrlError):
    """A bag is missing, truncated, corrupt or lacks a topic the tool needs."""
