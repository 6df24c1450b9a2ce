"""
The controller's run-time task interfaces: the FollowToolPath action and streamed inputs.

``~/follow_tool_path`` (baxter_constrained_ctrl_msgs/action/FollowToolPath): a goal is
checked before it is accepted (`ControlLoop.goal_refusal`); a rejected one's reason goes
to the log and ``/diagnostics`` (key ``goal_refused``; ``goals_refused`` counts them).
An accepted goal runs until its result (`runtime.tasks`): feedback at
``feedback_rate_hz``, published between periods; cancel brings the desired point to rest
within ``stop_time``. ``~/tool_target``
(geometry_msgs/PointStamped) and ``~/tool_velocity`` (geometry_msgs/TwistStamped, linear
part; a non-zero angular part is refused) stream a target to the servo filter once
``~/start_servo`` (std_srvs/Trigger) was called, or with ``servo_autostart``. Every
switch of task is logged; each goal's end goes to ``~/goal_records``
(baxter_constrained_ctrl_msgs/GoalRecord, the last `RECORDS_KEPT` kept for late joiners)
for bags and ``analyze``. Callbacks only convert messages and call the loop.
"""

from __future__ import annotations

import time

from action_msgs.msg import GoalStatus
from baxter_constrained_ctrl_msgs.action import FollowToolPath
from baxter_constrained_ctrl_msgs.msg import GoalRecord
from geometry_msgs.msg import PointStamped, TwistStamped
import numpy as np
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.qos import DurabilityPolicy, QoSProfile
from std_srvs.srv import Trigger

from .goal_messages import goal_from_msg, result_msg, seconds_to_duration
from ..interface import (BASE_FRAME, FOLLOW_TOOL_PATH_ACTION, GOAL_RECORDS_TOPIC, Metric,
                         START_SERVO_SERVICE, TOOL_TARGET_TOPIC, TOOL_VELOCITY_TOPIC)
from ..task import GoalCode, GoalResult

RECORDS_KEPT = 100
"""~/goal_records keeps this many of the last goals' records for late subscribers."""


class LoopActionServer(ActionServer):
    """
    An ActionServer whose goals run in the control loop; its execute step runs at their end.

    Jazzy's executors resume every coroutine in progress at each spin, before they wait
    (rclpy's ``Executor._wait_for_ready_callbacks``): an execute callback that awaits its
    goal's end makes every ``spin_once`` return at once, and the control thread would run a
    whole core, at SCHED_FIFO, for as long as a goal runs. Here an accepted goal is marked
    executing (``ServerGoalHandle.execute``, its status published) and given to ``begin``,
    with nothing left in progress; `finish` runs the execute step with the goal's result,
    which returns at once.
    """

    def __init__(self, node, action_type, name: str, begin, **callbacks) -> None:
        self._begin = begin
        super().__init__(node, action_type, name, self._runs_in_the_loop,
                         handle_accepted_callback=self._accepted, **callbacks)

    def _accepted(self, goal_handle) -> None:
        goal_handle.execute()
        self._begin(goal_handle)

    def notify_execute(self, goal_handle, execute_callback) -> None:
        """Schedule ``execute_callback``; none when a goal is accepted (it runs in the loop)."""
        if execute_callback is not None:
            super().notify_execute(goal_handle, execute_callback)

    def finish(self, goal_handle, result) -> None:
        """Send ``result`` (``FollowToolPath.Result``) of ``goal_handle``, its end state set."""
        self.notify_execute(goal_handle, lambda _: result)

    @staticmethod
    def _runs_in_the_loop(goal_handle):
        raise RuntimeError('a FollowToolPath goal runs in the control loop; finish() ends it')


class TaskServer:
    """The action server, the streamed inputs and ``~/start_servo`` of one controller node."""

    def __init__(self, node) -> None:
        self.node = node
        self.loop = node.loop
        self._pending: dict[str, object] = {}     # the goal handles, by goal id (hex)
        self.refused = ''                  # the last rejected goal's reason (diagnostics)
        self.refusals = 0                  # how many goals were rejected
        self._warned: set[str] = set()
        self._last_output = None
        self.server = LoopActionServer(
            node, FollowToolPath, FOLLOW_TOOL_PATH_ACTION, self._begin,
            goal_callback=self._on_goal, cancel_callback=self._on_cancel)
        self.records = node.create_publisher(GoalRecord, GOAL_RECORDS_TOPIC, QoSProfile(
            depth=RECORDS_KEPT, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        node.create_subscription(PointStamped, TOOL_TARGET_TOPIC, self._on_target, 10)
        node.create_subscription(TwistStamped, TOOL_VELOCITY_TOPIC, self._on_velocity, 10)
        node.create_service(Trigger, START_SERVO_SERVICE, self._on_start_servo)
        node.housekeeping.append((1.0 / node.loop.config.feedback_rate_hz, self._feedback))

    def status(self) -> dict[str, str]:
        """Return the task's key/values for ``/diagnostics``: source, goal, last refusal."""
        tasks = self.loop.tasks
        return {'task': str(tasks.source or ''),
                'goal': '' if tasks.goal is None else tasks.goal.goal_id,
                'goal_refused': self.refused, 'goals_refused': str(self.refusals)}

    def destroy(self) -> None:
        """Destroy the action server (its services and topics leave the graph)."""
        self.server.destroy()

    # --- the action ----------------------------------------------------------------------
    def _on_goal(self, request) -> GoalResponse:
        refusal = self.loop.goal_refusal(goal_from_msg(request), time.monotonic())
        if refusal is None:
            return GoalResponse.ACCEPT
        self.refused = f'{refusal[0].name}: {refusal[1]}'
        self.refusals += 1
        self.node.get_logger().warning(f'FollowToolPath goal rejected: {self.refused}')
        return GoalResponse.REJECT

    def _begin(self, goal_handle) -> None:
        goal_id = bytes(goal_handle.goal_id.uuid).hex()
        self._pending[goal_id] = goal_handle
        refused = self.loop.follow(goal_id, goal_from_msg(goal_handle.request),
                                   time.monotonic())
        if refused is not None:        # accepted, but the state changed before it began
            self._deliver(refused)
        else:
            self.node.get_logger().info(
                f'FollowToolPath goal {goal_id[:8]} started: '
                f'{len(goal_handle.request.points)} points')
        self.log_switches()

    def _on_cancel(self, goal_handle) -> CancelResponse:
        goal_id = bytes(goal_handle.goal_id.uuid).hex()
        if self.loop.cancel(goal_id, time.monotonic()):
            self.node.get_logger().info(f'FollowToolPath goal {goal_id[:8]} canceled: '
                                        'coming to rest')
            return CancelResponse.ACCEPT
        return CancelResponse.REJECT

    def after_period(self, output) -> None:
        """Deliver the results of goals that ended in this period; keep its output."""
        self._last_output = output
        if self.loop.tasks.finished:
            for result in self.loop.tasks.take_finished():
                self._deliver(result)
        if self.loop.tasks.switches:
            self.log_switches()

    def _deliver(self, result: GoalResult) -> None:
        goal_handle = self._pending.pop(result.goal_id, None)
        if goal_handle is None:
            return
        if goal_handle.status == GoalStatus.STATUS_CANCELING:
            goal_handle.canceled()
        elif result.code is GoalCode.SUCCESSFUL:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        said = (f'FollowToolPath goal {result.goal_id[:8]} ended: {result.code.name} '
                f'({result.message})')
        if result.code is GoalCode.SUCCESSFUL:
            self.node.get_logger().info(said)
        else:
            self.node.get_logger().warning(said)
        self.server.finish(goal_handle, result_msg(result))
        s = result.statistics
        self.records.publish(GoalRecord(
            goal_id=result.goal_id, first_stamp_ns=s.first_stamp_ns,
            last_stamp_ns=s.last_stamp_ns,
            error_code=int(result.code), error_string=result.message, max_error=s.max_error_m,
            rms_error=s.rms_error_m, max_constraint_error=s.max_constraint_error_m, w_m=s.W_M,
            w_c=s.W_C, fallbacks=s.fallbacks))

    def log_switches(self) -> None:
        """Say in the log what replaced what (`Tasks.switches`)."""
        for switch in self.loop.tasks.switches:
            self.node.get_logger().info(f'task switch: {switch}')
        self.loop.tasks.switches.clear()

    def _feedback(self) -> None:
        """Publish the active goal's feedback from the last period (between periods)."""
        goal, output = self.loop.tasks.goal, self._last_output
        if goal is None or output is None or not output.metrics:
            return
        goal_handle = self._pending.get(goal.goal_id)
        if goal_handle is None:
            return
        t = self.loop.task_time_s(time.monotonic())
        feedback = FollowToolPath.Feedback()
        feedback.time_from_start = seconds_to_duration(max(t - goal.start_s, 0.0))
        desired, actual = output.desired_position_m, output.tool_position_m
        error = desired - actual
        feedback.desired.x, feedback.desired.y, feedback.desired.z = desired.tolist()
        feedback.actual.x, feedback.actual.y, feedback.actual.z = actual.tolist()
        feedback.error.x, feedback.error.y, feedback.error.z = error.tolist()
        metrics = output.metrics
        feedback.constraint_error = metrics[Metric.CONSTRAINT_ERROR_MM] * 1e-3
        feedback.w_m_now, feedback.w_c_now = metrics[Metric.W_M], metrics[Metric.W_C]
        feedback.progress = goal.progress(t)
        goal_handle.publish_feedback(feedback)

    # --- streamed inputs -------------------------------------------------------------------
    def _on_start_servo(self, request, response):
        why = self.loop.start_servo(time.monotonic())
        self.log_switches()
        response.success = not why
        response.message = why or 'servoing: following ~/tool_target and ~/tool_velocity'
        return response

    def _on_target(self, msg: PointStamped) -> None:
        target = np.array([msg.point.x, msg.point.y, msg.point.z])
        self._stream(msg.header.frame_id, target, 'target_m')

    def _on_velocity(self, msg: TwistStamped) -> None:
        angular = (msg.twist.angular.x, msg.twist.angular.y, msg.twist.angular.z)
        if any(a != 0.0 for a in angular):
            self._warn_once('angular', f'{TOOL_VELOCITY_TOPIC}: a non-zero angular part is '
                            'refused (the tool point has a position only); message ignored')
            return
        linear = np.array([msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z])
        self._stream(msg.header.frame_id, linear, 'velocity_m_s')

    def _stream(self, frame: str, value: np.ndarray, kind: str) -> None:
        if frame not in ('', BASE_FRAME):
            self._warn_once(f'frame:{frame}', f'streamed input in frame {frame!r} refused: '
                            f"give it in '{BASE_FRAME}'")
            return
        if not np.all(np.isfinite(value)):
            self.node.get_logger().warning('streamed input with a non-finite value refused',
                                           throttle_duration_sec=1.0)
            return
        why = self.loop.servo_input(time.monotonic(), **{kind: value})
        if why:
            self.node.get_logger().warning(f'streamed input ignored: {why}',
                                           throttle_duration_sec=2.0)
        elif self.loop.tasks.switches:
            self.log_switches()

    def _warn_once(self, key: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.node.get_logger().warning(text)


__all__ = ['TaskServer']
