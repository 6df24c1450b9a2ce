"""
A node's life as ``main()`` runs it: --help, start-up refusal, signals, a bounded stop.

Nodes are started with rclpy's own signal handling off, so that SIGINT and SIGTERM
reach the node's ``finally`` block while the context is still valid and a last zero
command can still be published; a stop that hangs in rclpy's shutdown ends the process
after `STOP_DEADLINE_S`. Its ``--params-file`` files are read as the offline tools read
them once ROS 2 has read them (`parameters.check_parameter_files`); without a log
directory (no HOME) it logs to the console only (`ros_arguments`).
"""

from __future__ import annotations

import gc
import os
from pathlib import Path
import signal
import sys
import threading
from typing import Callable, Iterable

import rclpy
from rclpy.exceptions import NameValidationException, ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from .parameters import check_parameter_files, parameter_file_problem, print_help, wants_help
from ..errors import BaxterCtrlError
from ..params import ParameterSpec


STOP_REQUESTED = threading.Event()
"""Set by SIGINT or SIGTERM in a node started by `run_node`."""
STOP_DEADLINE_S = 5.0
"""A node told to stop exits within this long [s], even if rclpy's shutdown hangs."""
NO_LOG_FILE = ('no log file: HOME is not set, nor ROS_LOG_DIR or ROS_HOME (where ROS 2 '
               'keeps its logs); logging to the console only')
"""What a node started without a log directory says once."""


def needs_log_fallback() -> bool:
    """
    Return True if ROS 2 can find no log directory here.

    As rcl_logging looks for it: ``ROS_LOG_DIR``, else ``ROS_HOME/log``, else
    ``~/.ros/log``, where a leading ``~`` needs ``HOME``.
    """
    for variable in ('ROS_LOG_DIR', 'ROS_HOME'):
        value = os.environ.get(variable)
        if value:
            return value.startswith('~') and not os.environ.get('HOME')
    return not os.environ.get('HOME')


def ros_arguments(argv: list[str]) -> list[str]:
    """
    Return ``argv`` for ``rclpy.init``: as it is, or without the log file if none can be kept.

    ROS 2 refuses to start (``Failed to get logging directory``) when it cannot find
    where to write its log file; the console and /rosout need none.
    """
    if needs_log_fallback():
        return [*argv, '--ros-args', '--disable-external-lib-logs']
    return list(argv)


def _exit_after_deadline() -> None:
    """
    Start the stop's deadline: `os._exit` if the process is still there after it.

    A normal stop takes under a second here (last zero command, node and context
    destroyed); rclpy's executor and context shutdown is known to hang now and then (a
    node outlived the killed demo by 15 s in 2 of about 10 full test runs). A controller
    told to stop must not linger; the arm itself stops on its command timeout.
    """
    def exit_now() -> None:
        print(f'{Path(sys.argv[0]).name}: not stopped {STOP_DEADLINE_S:g} s after the stop '
              'request (rclpy shutdown hung); exiting', file=sys.stderr, flush=True)
        os._exit(1)
    timer = threading.Timer(STOP_DEADLINE_S, exit_now)
    timer.daemon = True                # a stop that finishes in time ends the process
    timer.start()


def init_without_signal_handlers(argv: list[str] | None, interrupt_raises: bool = True) -> None:
    """
    Initialise rclpy; SIGINT and SIGTERM set `STOP_REQUESTED`.

    With ``interrupt_raises`` they also raise KeyboardInterrupt, which ends ``rclpy.spin``;
    a node that runs its own loop polls `STOP_REQUESTED` instead, so that the exception
    never has to cross rclpy's C++ executor.
    """
    rclpy.init(args=ros_arguments(sys.argv if argv is None else argv),
               signal_handler_options=SignalHandlerOptions.NO)

    def interrupt(signum, frame):
        if not STOP_REQUESTED.is_set():
            STOP_REQUESTED.set()
            _exit_after_deadline()
        if interrupt_raises:
            raise KeyboardInterrupt(signal.Signals(signum).name)

    signal.signal(signal.SIGINT, interrupt)
    signal.signal(signal.SIGTERM, interrupt)
    signal.signal(signal.SIGHUP, interrupt)      # the terminal closed: stop like Ctrl-C


def running(node: Node) -> bool:
    """Return whether ``node`` should keep going: its context is up, no stop was asked."""
    return node.context.ok() and not STOP_REQUESTED.is_set()


STARTUP_ERRORS = (ParameterException, NameValidationException, BaxterCtrlError)
"""What a node's start-up raises for bad parameters: refused with the reason, exit 2."""


def run_node(prog: str, summary: str, specs: Iterable[ParameterSpec],
             make_node: Callable[[], Node], startup_errors: tuple,
             before_exit: Callable[[Node], None] | None = None,
             argv: list[str] | None = None,
             spin: Callable[[Node], None] = rclpy.spin, interrupt_raises: bool = True) -> int:
    """
    Run a node as ``main()`` does: --help, start-up refusal, spin, clean exit.

    Returns the exit status: 0, or 2 when the node refuses to start (``startup_errors``),
    with the reason on stderr. ``before_exit`` runs while the context is still valid (the
    controller publishes its last zero command there). ``spin`` runs the node
    (``rclpy.spin`` unless the node keeps its own time; such a ``spin`` returns once
    `STOP_REQUESTED` is set, and is run with ``interrupt_raises=False``).
    """
    argv = list(sys.argv if argv is None else argv)
    try:
        if wants_help(argv):
            return _help(prog, summary, specs)
        init_without_signal_handlers(argv, interrupt_raises)
    except (_rclpy.RCLError, _rclpy.RCLInvalidROSArgsError, _rclpy.UnknownROSArgsError) as exc:
        # a bad --ros-args: a missing or invalid --params-file, -p name:= with no value;
        # where ROS 2's reason for a file is terse, the tools' reason is added
        also = parameter_file_problem(argv)
        print(f'{prog}: refusing to start: {str(exc).splitlines()[0]}'
              + (f' ({" ".join(also.split())})' if also else ''), file=sys.stderr)
        return 2
    except KeyboardInterrupt:              # Ctrl-C while starting: nothing was commanded yet
        print(f'{prog}: interrupted while starting', file=sys.stderr)
        return 130
    try:
        check_parameter_files(argv)        # what ROS 2 read, read as the tools read it
        node = make_node()
    except startup_errors + STARTUP_ERRORS as exc:
        print(f'{prog}: refusing to start: {" ".join(str(exc).split())}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    except KeyboardInterrupt:          # Ctrl-C while starting: nothing was commanded yet
        print(f'{prog}: interrupted while starting', file=sys.stderr)
        rclpy.try_shutdown()
        return 130
    if needs_log_fallback():
        node.get_logger().warning(NO_LOG_FILE)
    # Everything built so far (modules, model, compiled kernels) lives as long as the
    # process: keep the garbage collector from re-scanning it, which took tens of ms in
    # a full collection and stalled a period now and then.
    gc.collect()
    gc.freeze()
    try:
        spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if before_exit is not None:
            try:
                before_exit(node)
            except Exception:  # noqa: B902 - the context may already be gone
                pass
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _help(prog: str, summary: str, specs: Iterable[ParameterSpec]) -> int:
    """Print --help; into a closed pipe (``| head``) end quietly, as a filter does."""
    try:
        print_help(prog, summary, specs)
        sys.stdout.flush()
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE
    return 0


__all__ = ['init_without_signal_handlers', 'NO_LOG_FILE', 'ros_arguments', 'run_node',
           'running', 'STARTUP_ERRORS', 'STOP_DEADLINE_S', 'STOP_REQUESTED']
