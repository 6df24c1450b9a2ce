"""
Exception types of the package: every error it raises derives from `BaxterCtrlError`.

Also `shown`, how a message names a value it was given: briefly.
"""

import reprlib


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


SHOWN_CHARACTERS = 80
"""A value named in a message is cut to about this many characters (`shown`)."""


def shown(value: object, limit: int = SHOWN_CHARACTERS) -> str:
    """
    Return ``repr(value)`` for a message, cut to ``limit`` characters, with its size if cut.

    Every message built from input names values through this: a file or an argument can
    be of any size, a message cannot. Long strings and lists are abbreviated while they are
    rendered (`reprlib`), so a huge value is never rendered whole.
    """
    brief = reprlib.Repr()
    brief.maxstring = brief.maxother = limit
    brief.maxlist = brief.maxtuple = brief.maxdict = brief.maxset = 8
    brief.maxlevel = 3
    text = brief.repr(value)
    size = ''
    if isinstance(value, str) and len(value) > limit:
        size = f' ({len(value)} characters)'
    elif isinstance(value, (list, tuple, dict)) and len(value) > brief.maxlist:
        size = f' ({len(value)} entries)'
    return (text if len(text) <= limit else text[:limit - 3] + '...') + size
