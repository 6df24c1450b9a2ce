"""
A node program's first second: Ctrl-C before the node's own handlers ends it quietly.

Importing a node (rclpy, NumPy, Pinocchio, the compiled kernels) takes about a second;
until `lifecycle.run_node` installs its handlers, Python's default one would end the
start with a traceback of whatever import it interrupted. `interrupt_quietly` puts one
in its place that says one line and exits with status 130. The console scripts start
here (`controller_node`, `mock_baxter`); ``python -m baxter_constrained_ctrl.nodes.<node>``
gets the same from the package's ``__init__`` (`guard_node_program`). Only the standard
library is imported here.
"""

from __future__ import annotations

import importlib
import os
import signal
import sys

NODE_PROGRAMS = ('controller_node', 'mock_baxter')
"""The node modules that run as programs."""


def interrupt_quietly(prog: str) -> None:
    """
    Until a node's own handlers replace it, SIGINT ends the process in one line (130).

    At once (`os._exit`): an exception raised inside an import may be turned into another
    one by the extension being loaded (NumPy reports an ImportError), and nothing needs
    cleaning up before the node exists.
    """
    def stop(signum, frame):
        print(f'{prog}: interrupted while starting', file=sys.stderr, flush=True)
        os._exit(128 + signum)
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:   # not if ignored
        signal.signal(signal.SIGINT, stop)


def guard_node_program(argv: list[str] | None = None) -> None:
    """Call `interrupt_quietly` if this process runs ``python -m ...nodes.<node>``."""
    argv = list(getattr(sys, 'orig_argv', []) if argv is None else argv)
    if '-m' in argv[:-1]:
        module = argv[argv.index('-m') + 1]
        package, _, name = module.rpartition('.')
        if package == __package__ and name in NODE_PROGRAMS:
            interrupt_quietly(name)


def _run(name: str) -> int:
    interrupt_quietly(name)
    return importlib.import_module(f'{__package__}.{name}').main()


def controller_node() -> int:
    """Console script ``controller_node``."""
    return _run('controller_node')


def mock_baxter() -> int:
    """Console script ``mock_baxter``."""
    return _run('mock_baxter')


__all__ = ['controller_node', 'guard_node_program', 'interrupt_quietly', 'mock_baxter',
           'NODE_PROGRAMS']
