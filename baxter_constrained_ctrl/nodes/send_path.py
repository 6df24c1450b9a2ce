"""
``baxter_ctrl send-path``: a waypoints file sent as a FollowToolPath goal, and its result.

The file's rows ``(t, x, y, z)`` (`params.waypoints.read_waypoints`) become the goal's
points, velocities NaN (interpolated by the node), frame '' (the base frame). A waypoints
file for the built-in trajectory starts with a row ``t = 0`` at offset 0: of a relative
goal that row is where the path starts anyway and is dropped; any other row at ``t <= 0``
is refused (a goal's times are > 0). A rejected goal's reason is what the controller puts
in ``/diagnostics`` (key ``goal_refused``), heard by subscribing before the goal is sent.
`PathSender` works on any node whose executor spins on another thread (the demo's too).
"""

from __future__ import annotations

import math
import threading
import time
from typing import Callable

import numpy as np

from ..errors import BaxterCtrlError, InvalidInput
from ..interface import (CONTROLLER_NODE, DIAGNOSTICS_TOPIC, FOLLOW_TOOL_PATH_ACTION,
                         private_name)
from ..task import GoalCode, ToolPathGoal

SERVER_TIMEOUT_S = 5.0
"""How long to wait for the action server [s]."""
ANSWER_TIMEOUT_S = 10.0
"""How long to wait for a goal to be accepted or rejected [s]."""
REFUSAL_WAIT_S = 1.0
"""How long to wait, after a rejection, for ``/diagnostics`` to carry its reason [s]."""
CANCEL_WAIT_S = 5.0
"""How long to wait, after a cancel, for the goal's result [s]."""
SERVER_GONE_S = 3.0
"""A goal whose action server has been gone this long is given up [s]."""
POLL_S = 0.02

Feedback = Callable[[float, float], None]
"""Called with the feedback's progress (0..1) and ``|e|`` [mm]."""


def goal_from_waypoints(times_s: np.ndarray, positions_m: np.ndarray, *, relative: bool,
                        path_tolerance_m: float = 0.0, goal_tolerance_m: float = 0.0,
                        goal_time_tolerance_s: float = 0.0) -> ToolPathGoal:
    """
    Return the goal of a waypoints file's rows, times (n,) [s] and positions (n, 3) [m].

    Tolerances as the goal's (`ToolPathGoal`), named by their options in errors. A
    leading row at ``t = 0`` with offset 0 of a ``relative`` goal is dropped; any other
    row at ``t <= 0`` raises `InvalidInput` naming it (the file's waypoints counted from 1).
    """
    for name, value in (('--path-tolerance', path_tolerance_m),
                        ('--goal-tolerance', goal_tolerance_m),
                        ('--goal-time-tolerance', goal_time_tolerance_s)):
        if not math.isfinite(value) or (name == '--goal-time-tolerance' and value < 0.0):
            raise InvalidInput(f'{name} must be a finite number'
                               f'{" >= 0" if name == "--goal-time-tolerance" else ""}, got '
                               f'{value:g}')
    times, positions = np.asarray(times_s, dtype=float), np.asarray(positions_m, dtype=float)
    if len(times) and relative and times[0] == 0.0 and not np.any(positions[0]):
        times, positions = times[1:], positions[1:]        # where a relative path starts
    early = np.flatnonzero(times <= 0.0)
    if len(early):
        row = int(early[0]) + (len(times_s) - len(times)) + 1
        raise InvalidInput(
            f"waypoint {row} has t = {times[early[0]]:g} s: a goal's times must be > 0 (a first "
            'row t = 0 at offset 0 is dropped only with --relative, where the path starts '
            'anyway)')
    if not len(times):
        raise InvalidInput('the file holds no waypoint after t = 0: a goal needs at least one')
    return ToolPathGoal(times_s=times, positions_m=positions,
                        velocities_m_s=np.full_like(positions, np.nan), relative=relative,
                        path_tolerance_m=path_tolerance_m, goal_tolerance_m=goal_tolerance_m,
                        goal_time_tolerance_s=goal_time_tolerance_s)


def result_summary(result, canceled: bool = False) -> dict:
    """Return a FollowToolPath result as the command's JSON (lengths in mm)."""
    try:
        code = GoalCode(result.error_code).name
    except ValueError:
        code = f'UNKNOWN({result.error_code})'
    return {'accepted': True, 'canceled': canceled, 'error_code': int(result.error_code),
            'code': code, 'error_string': result.error_string,
            'max_error_mm': result.max_error * 1e3, 'rms_error_mm': result.rms_error * 1e3,
            'max_constraint_error_mm': result.max_constraint_error * 1e3,
            'W_M': result.w_m, 'W_C': result.w_c, 'fallbacks': int(result.fallbacks)}


class PathSender:
    """A FollowToolPath client of one controller, and its ``goal_refused`` on /diagnostics."""

    def __init__(self, node, controller: str = CONTROLLER_NODE) -> None:
        from baxter_constrained_ctrl_msgs.action import FollowToolPath
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.action import ActionClient
        self.action = private_name(FOLLOW_TOOL_PATH_ACTION, controller)
        self._node = node
        self.client = ActionClient(node, FollowToolPath, self.action)
        self._status_name = f'{controller}: constrained controller'
        self.refused: str | None = None     # the last goal_refused heard (None: none yet)
        self.refusals = 0                   # goals_refused: how many the node rejected
        node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self._on_diagnostics, 10)

    def destroy(self) -> None:
        """Destroy the action client (rclpy's destroy_node leaves waitables)."""
        self.client.destroy()

    def _in_executor(self, call: Callable[[], object]):
        """
        Return ``call()`` run in the thread that spins the node (`Future` calls of the client).

        rclpy's ActionClient files a request's sequence number only after sending it: a
        response that the spinning thread takes in between is dropped as "unexpected", and
        the request waits forever. Sending from the spinning thread closes that window.
        """
        executor = self._node.executor
        if executor is None:
            return call()
        task = executor.create_task(call)
        if not _poll_until(task.done, ANSWER_TIMEOUT_S):
            raise BaxterCtrlError(f'the node did not spin within {ANSWER_TIMEOUT_S:g} s')
        return task.result()

    def _on_diagnostics(self, msg) -> None:
        for status in msg.status:
            if status.name == self._status_name:
                values = {v.key: v.value for v in status.values}
                self.refused = values.get('goal_refused', '')
                self.refusals = int(values.get('goals_refused', '0') or 0)

    def wait_for_server(self, timeout_s: float = SERVER_TIMEOUT_S) -> None:
        """Return once the action server is there and serving; else `BaxterCtrlError`."""
        if not self.client.wait_for_server(timeout_sec=timeout_s):
            raise BaxterCtrlError(f'no action server {self.action} within {timeout_s:g} s: is '
                                  'the controller running, on this ROS_DOMAIN_ID?')
        # its diagnostics say it serves (a goal sent before would wait in a queue), and
        # give the last refusal before this goal's
        if not _poll_until(lambda: self.refused is not None, timeout_s):
            raise BaxterCtrlError(f'{self.action} is there but its node is not running yet '
                                  f'(no {self._status_name!r} on {DIAGNOSTICS_TOPIC} within '
                                  f'{timeout_s:g} s; a first start compiles its kernels): '
                                  'try again once it is')

    def run(self, goal: ToolPathGoal, on_feedback: Feedback | None = None,
            check: Callable[[], None] | None = None) -> dict:
        """
        Send ``goal``, wait for its result and return it (`result_summary`).

        A rejected goal returns ``{'accepted': False, 'reason': ...}``. Ctrl-C cancels the
        goal, waits up to `CANCEL_WAIT_S` for its result and returns it with
        ``'interrupted': True``. ``check`` is called every poll (it may raise).
        """
        def feedback(msg) -> None:
            if on_feedback is not None:
                f = msg.feedback
                on_feedback(f.progress, 1e3 * float(np.linalg.norm(
                    (f.error.x, f.error.y, f.error.z))))
        from .goal_messages import goal_msg
        before = self.refusals
        msg = goal_msg(goal)
        answer = self._in_executor(
            lambda: self.client.send_goal_async(msg, feedback_callback=feedback))
        if not _poll_until(answer.done, ANSWER_TIMEOUT_S, check):
            raise BaxterCtrlError(f'{self.action} did not answer the goal within '
                                  f'{ANSWER_TIMEOUT_S:g} s')
        handle = answer.result()
        if not handle.accepted:
            _poll_until(lambda: self.refusals > before, REFUSAL_WAIT_S)
            return {'accepted': False, 'reason': self.refused or 'the controller did not say '
                    'why (no goal_refused on /diagnostics)'}
        result = self._in_executor(handle.get_result_async)
        try:
            self._wait_for_result(result, check)
        except KeyboardInterrupt:
            self._in_executor(handle.cancel_goal_async)
            if not _poll_until(result.done, CANCEL_WAIT_S):
                return {'accepted': True, 'interrupted': True, 'canceled': True,
                        'code': None, 'error_string': f'no result within {CANCEL_WAIT_S:g} s '
                        'of the cancel'}
            return {**result_summary(result.result().result, canceled=True), 'interrupted': True}
        return result_summary(result.result().result)

    def _wait_for_result(self, result, check) -> None:
        gone_since = None
        while not result.done():
            time.sleep(POLL_S)
            if check is not None:
                check()
            if self.client.server_is_ready():
                gone_since = None
            elif gone_since is None:
                gone_since = time.monotonic()
            elif time.monotonic() - gone_since > SERVER_GONE_S:
                raise BaxterCtrlError(f'{self.action} went away before the goal ended')


def _poll_until(predicate: Callable[[], object], timeout_s: float,
                check: Callable[[], None] | None = None) -> bool:
    """Sleep until ``predicate()`` (True) or ``timeout_s`` passed (False), calling ``check``."""
    end = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > end:
            return False
        if check is not None:
            check()
        time.sleep(POLL_S)
    return True


def send_path(goal: ToolPathGoal, controller: str = CONTROLLER_NODE,
              on_feedback: Feedback | None = None) -> dict:
    """Send ``goal`` to ``controller`` from a node of this process; return `PathSender.run`'s."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from .lifecycle import ros_arguments
    # no rclpy signal handlers: Ctrl-C reaches PathSender.run, which cancels the goal
    rclpy.init(args=ros_arguments([]), signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('baxter_ctrl_send_path')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    sender = PathSender(node, controller)
    try:
        spinner.start()
        sender.wait_for_server()
        return sender.run(goal, on_feedback)
    finally:
        executor.shutdown()
        if spinner.is_alive():
            spinner.join(timeout=5.0)
        sender.destroy()
        node.destroy_node()
        rclpy.try_shutdown()


__all__ = ['goal_from_waypoints', 'PathSender', 'result_summary', 'send_path']
