"""
controller_node: joint states in, joint velocity commands out, at a fixed rate.

``ros2 run baxter_constrained_ctrl controller_node --ros-args --params-file
config/controller.yaml``. Topics: ``joint_state_topic`` (sensor_msgs/JointState) in;
``command_topic`` (std_msgs/Float64MultiArray, or sensor_msgs/JointState with
``command_type: joint_state``, or Baxter's baxter_core_msgs/JointCommand with
``command_type: baxter_joint_command``, which also publishes the command timeout and the
joint-state rate and tracks only while ``/robot/state`` says the robot is enabled) out;
``~/desired_tool_position`` and ``~/tool_position``
(geometry_msgs/PointStamped, base frame ``right_arm_mount``), ``~/metrics``
(sensor_msgs/JointState: one named value per metric), ``/diagnostics``,
``/robot_description`` (std_msgs/String, the URDF, transient local, once) and ``~/markers``
(visualization_msgs/MarkerArray: plane, C, tool, paths; 2 Hz, markers.py). Services
``~/start`` and ``~/stop`` (std_srvs/Trigger); the tasks given at run time (the
FollowToolPath action, streamed targets, ``~/start_servo``) are `TaskServer`'s
(task_server.py). The logic is `ControlLoop`'s; `CommandPort`,
`BaxterInterface` and `Diagnostics` carry the command, Baxter's own topics and the status;
`main` runs the periods on the node's own clock (`spin_periodic`), the callbacks between.
"""

from __future__ import annotations

from array import array
import math
import sys
import time
from typing import Callable

from geometry_msgs.msg import PointStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rclpy.time import Time
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from .baxter_interface import BaxterInterface
from .command_port import CommandPort
from .diagnostics import Diagnostics
from .executors import configure_realtime, serving
from .lifecycle import run_node, running
from .markers import marker_specs, serialize_marker_array
from .parameters import declare_all, StartupParameters
from .periodic import QuietCollector, QuietTasks, spin_periodic
from .ros_common import LATCHED, stamp_ns
from .task_server import TaskServer
from ..errors import BaxterCtrlError
from ..interface import (BASE_FRAME, CONTROLLER_NODE, DESIRED_TOPIC, MARKERS_TOPIC, Metric,
                         METRICS_TOPIC, ROBOT_DESCRIPTION_TOPIC, START_SERVICE, STOP_SERVICE,
                         TOOL_TOPIC)
from ..params import CONTROLLER_PARAMETERS, ControllerConfig, SPECS, validate
from ..precompile import preparing_kernels
from ..resources import urdf_path
from ..runtime.budget import measure_step, OverloadMonitor
from ..runtime.control_loop import ControlLoop, Mode
from ..runtime.scene import SceneRecorder

BETWEEN_RUNS = frozenset({'constraint_anchor'})
"""Run-time parameters refused while tracking (they shape a run from its start)."""
COMMANDER_CHECK_PERIOD_S = 0.5
"""How often the graph is asked whether another node commands the arm [s]."""
UNKNOWN_NODE = '_NODE_NAME_UNKNOWN_'
"""The graph's name of an endpoint whose node is gone (killed, its lease not yet over)."""
MARKER_PERIOD_S = 0.5
"""~/markers is published this often, between periods."""
NO_INPUT_WARNING_PERIOD_S = 5.0
"""While no fresh joint state comes, the console says so this often [s]."""


class StartupError(Exception):
    """The node's parameters are not usable: it must not run."""


class ControllerNode(StartupParameters, Node):
    """Thin shell around `ControlLoop`: parameters, topics, services, timer."""

    parameter_specs = CONTROLLER_PARAMETERS

    def __init__(self, own_timer: bool = True, **kwargs) -> None:
        """
        Declare the parameters, build the loop, and create topics and services.

        With ``own_timer`` (the default, for any executor) rclpy timers run the periods
        and the ``housekeeping``; `main` passes False and runs both with `spin_periodic`
        instead (the housekeeping between periods, `QuietTasks`).
        """
        super().__init__(CONTROLLER_NODE, **kwargs)
        self.housekeeping: list[tuple[float, Callable[[], None]]] = []
        """(period [s], callback): what runs every so often beside the periods."""
        try:
            values = declare_all(self, CONTROLLER_PARAMETERS)
            self.loop = ControlLoop(ControllerConfig(values), live=True, warm=False)
        except (ParameterException, BaxterCtrlError) as exc:
            raise StartupError(str(exc)) from None
        config = self.loop.config
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self.command = CommandPort(self, config.command_type, config.command_topic,
                                   self.loop.joints)
        self.baxter: BaxterInterface | None = None
        if config.command_type == 'baxter_joint_command':
            self.baxter = BaxterInterface(self, config)
            self.housekeeping.append(self.baxter.housekeeping)
        self.desired_pub = self.create_publisher(PointStamped, DESIRED_TOPIC, 10)
        self.actual_pub = self.create_publisher(PointStamped, TOOL_TOPIC, 10)
        self.metrics_pub = self.create_publisher(JointState, METRICS_TOPIC, 10)
        self.diagnostics = Diagnostics(self)
        self.description_pub = self.create_publisher(String, ROBOT_DESCRIPTION_TOPIC, LATCHED)
        self.description_pub.publish(String(data=urdf_path().read_text()))
        self.markers_pub = self.create_publisher(MarkerArray, MARKERS_TOPIC, 1)
        self.scene = SceneRecorder()
        self.housekeeping.append((MARKER_PERIOD_S, self._publish_markers))
        self.create_subscription(JointState, config.joint_state_topic, self._on_joint_state,
                                 qos_profile_sensor_data)
        self.create_service(Trigger, START_SERVICE, self._on_start)
        self.create_service(Trigger, STOP_SERVICE, self._on_stop)
        self.housekeeping.append((COMMANDER_CHECK_PERIOD_S, self._check_other_commanders))
        self.housekeeping.append((COMMANDER_CHECK_PERIOD_S, self._check_joint_state_sources))
        self.period_s = 1.0 / config.rate_hz
        self._timer_origin = time.monotonic()
        self._periods = 0
        self.skipped_periods = 0           # periods that never started (overrun)
        self._desired_msg, self._actual_msg = PointStamped(), PointStamped()
        self._desired_msg.header.frame_id = self._actual_msg.header.frame_id = BASE_FRAME
        self._metrics_msg, self._metrics_names = JointState(), ()
        self._overloaded = None            # the overload fault of the last periods, or None
        self.busy_s = 0.0                  # how long the last period took, publishing included
        with preparing_kernels(self.get_logger()):   # compiled or loaded, and how long
            self.loop.warm_up()
        self._check_budget(config)
        # the task interfaces once the node can serve them: a goal sent earlier would wait
        self.tasks = TaskServer(self)
        # the overruns of periods on the node's own grid (main()); on an rclpy timer of the
        # caller's executor the node does not own its timing
        self.overload = None if own_timer else OverloadMonitor(self.period_s)
        if own_timer:                      # last: everything is in the housekeeping by now
            self.timer = self.create_timer(self.period_s, self._on_timer)
            for period_s, callback in self.housekeeping:
                self.create_timer(period_s, callback)
        self.get_logger().info(
            f'{config.controller} controller at {config.rate_hz:g} Hz on '
            f'{config.joint_state_topic} -> {self.command.topic_name} ({config.command_type})')

    def _check_budget(self, config: ControllerConfig) -> None:
        """Time the step here, in this thread; refuse to start if it does not fit the budget."""
        budget = measure_step(ControlLoop(config, warm=False))
        why = budget.refusal()
        if why and not config.allow_overload:
            self.destroy_node()            # nothing of it stays on the graph
            raise StartupError(why)
        if why:
            self.get_logger().warning(f'{why}; running anyway (allow_overload)')
        else:
            self.get_logger().info(
                f'control step {budget.p99_s * 1e3:.3f} ms (p99) of a '
                f'{budget.budget_s * 1e3:g} ms budget (step_budget {config.step_budget:g} T)')

    # --- callbacks: message -> arrays -> one core call -> message ----------------------
    def _on_joint_state(self, msg: JointState) -> None:
        received = time.monotonic()
        stamp = stamp_ns(msg.header.stamp)
        # how long ago the arm was there: the stamp against this node's clock (the same
        # clock on one machine, NTP-synchronised against a robot); the gate refuses a stamp
        # further than max_clock_offset from it, in the past or the future
        age = (self.get_clock().now().nanoseconds - stamp) * 1e-9
        fault = self.loop.on_joint_state(msg.name, msg.position, stamp, received,
                                         received - age)
        if fault is not None:
            self.get_logger().warn(f'joint state refused: {fault.message}',
                                   throttle_duration_sec=1.0)

    def _live_publishers(self, topic: str) -> list[tuple[str, bytes]]:
        """Return ``(node, endpoint id)`` of every live publisher on ``topic`` (the graph)."""
        # a process killed leaves its endpoints in the graph until their lease ends, under
        # no node name: it publishes nothing any more
        return [(f'{i.node_namespace.rstrip("/")}/{i.node_name}', bytes(i.endpoint_gid))
                for i in self.get_publishers_info_by_topic(topic)
                if i.node_name != UNKNOWN_NODE]

    def _check_other_commanders(self) -> None:
        """One controller per arm: halt while another node publishes on our command topic."""
        # by count, not by name: two controllers may well both be called controller_node
        publishers = self._live_publishers(self.command.topic_name)
        self.loop.set_other_commanders([name for name, _ in publishers]
                                       if len(publishers) > 1 else [])

    def _check_joint_state_sources(self) -> None:
        """One robot per controller: halt while more than one node publishes joint states."""
        self.loop.set_joint_state_publishers(
            self._live_publishers(self.loop.config.joint_state_topic))

    def _on_timer(self) -> None:
        called = time.monotonic()
        # rclpy timers fire on multiples of the period from their start: the period this
        # call belongs to started at `scheduled`; a late start shows as the difference
        periods = max(math.floor((called - self._timer_origin) / self.period_s),
                      self._periods + 1)
        skipped = max(periods - self._periods - 1, 0)
        self._periods = periods
        self.run_period(self._timer_origin + periods * self.period_s, called, skipped)

    def run_period(self, scheduled: float, called: float, skipped: int = 0) -> None:
        """Run the period that was due at ``scheduled`` and began at ``called`` (monotonic s)."""
        self.skipped_periods += skipped
        if self.baxter is not None:
            self.loop.set_robot_ready(*self.baxter.ready(called))
        output = self.loop.step(called)
        self.command.publish(output.theta_dot)
        published = time.monotonic()
        self.tasks.after_period(output)
        stamp = self.get_clock().now().to_msg()
        if output.metrics:
            output.metrics[Metric.PERIOD_LATENESS_MS] = (called - scheduled) * 1e3
            output.metrics[Metric.PUBLISH_LATENCY_MS] = (published - scheduled) * 1e3
            output.metrics[Metric.SKIPPED_PERIODS] = float(self.skipped_periods)
            output.metrics[Metric.PREVIOUS_PERIOD_BUSY_MS] = self.busy_s * 1e3
            # desired: at the control time; actual and metrics: at the joint state they
            # were computed from, so an analysis can pair them with it exactly
            measured = Time(nanoseconds=output.input_stamp_ns).to_msg()
            self._publish_point(self.desired_pub, self._desired_msg, output.desired_position_m,
                                stamp)
            self._publish_point(self.actual_pub, self._actual_msg, output.tool_position_m,
                                measured)
            self._publish_metrics(output.metrics, measured)
            self.scene.record(called, self.loop.start_time_s, self.loop.start_anchor,
                              output.tool_position_m, output.desired_position_m,
                              output.constraint_position_m,
                              output.metrics[Metric.CONSTRAINT_ERROR_MM])
        self.diagnostics.publish(output, self.loop.controller_name, self.loop.fallbacks,
                                 self.skipped_periods, self._overloaded, self.tasks.status())
        if not output.input_age_s <= self.loop.config.joint_state_timeout:
            self._say_no_input(output.input_age_s)
        self.busy_s = time.monotonic() - called
        if self.overload is not None:
            self._overloaded = self.overload.add(called, self.busy_s, skipped)

    def _say_no_input(self, age_s: float) -> None:
        """Say on the console (throttled) that no fresh joint state comes, and where from."""
        since = 'none has arrived yet' if math.isinf(age_s) else f'the last came {age_s:.1f} s ago'
        self.get_logger().warning(
            f'waiting for joint states on {self.loop.config.joint_state_topic} ({since})',
            throttle_duration_sec=NO_INPUT_WARNING_PERIOD_S)

    def _publish_markers(self) -> None:
        """Publish the scene of the run (plane, C, tool, paths) as CDR bytes (markers.py)."""
        scene = self.scene.scene()
        if scene is not None:
            stamp = self.get_clock().now().to_msg()
            self.markers_pub.publish(serialize_marker_array(marker_specs(scene), stamp.sec,
                                                            stamp.nanosec))

    def _on_start(self, request, response):
        why = self.loop.start(time.monotonic())
        response.success = not why
        response.message = why or 'tracking started from the current pose'
        return response

    def _on_stop(self, request, response):
        self.loop.stop()
        self.command.publish_zero()
        response.success = True
        response.message = 'stopped: zero velocity, idle'
        return response

    def _check_parameters(self, parameters) -> SetParametersResult:
        """
        Accept or refuse a set of changes of dynamic parameters, with the reason.

        No side effects; the others are refused before (`StartupParameters`).
        """
        changes = {}
        for parameter in parameters:
            if parameter.name not in SPECS:
                continue
            mid_run = self.loop.mode in (Mode.TRACKING, Mode.PAUSED)
            if parameter.name in BETWEEN_RUNS and mid_run:
                return SetParametersResult(
                    successful=False, reason=f'{parameter.name} changes only between runs; '
                    'call ~/stop first (it takes effect at the next ~/start)')
            try:
                changes[parameter.name] = validate(parameter.name, parameter.value, SPECS)
                if parameter.name == 'controller' and changes['controller'] == 'sqp':
                    raise BaxterCtrlError('controller sqp is an offline reference only')
            except BaxterCtrlError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        try:                               # the rules between parameters (kp T < 1, ...)
            self.loop.config.with_values(**changes)
        except BaxterCtrlError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters) -> None:
        """Apply accepted changes (rclpy calls this only after `_check_parameters` agreed)."""
        changes = {p.name: validate(p.name, p.value, SPECS) for p in parameters
                   if p.name in SPECS}
        if changes:
            self.loop.update(**changes)
            self.get_logger().info(f'parameters changed: {changes}')

    def destroy_node(self) -> None:
        """Destroy the node and its action server (rclpy's destroy_node leaves waitables)."""
        tasks = getattr(self, 'tasks', None)
        if tasks is not None:
            tasks.destroy()
        super().destroy_node()

    # --- messages ------------------------------------------------------------------------
    def publish_final(self) -> None:
        """On exit: a zero command, Baxter's 100 Hz joint states back, both delivered."""
        self.command.publish_zero(wait_for_ack=True)
        if self.baxter is not None:
            self.baxter.restore()

    # The period's messages are built once and refilled: a message's constructor and its
    # per-element type checks of Python lists cost more than the publication itself;
    # array('d') fields are taken as they are.
    @staticmethod
    def _publish_point(publisher, msg: PointStamped, position, stamp) -> None:
        msg.header.stamp = stamp
        msg.point.x, msg.point.y, msg.point.z = position.tolist()
        publisher.publish(msg)

    def _publish_metrics(self, metrics: dict, stamp) -> None:
        names = tuple(metrics)
        if names != self._metrics_names:       # the set of metrics changes rarely
            self._metrics_names = names
            self._metrics_msg.name = [str(name) for name in names]
        self._metrics_msg.position = array('d', metrics.values())
        self._metrics_msg.header.stamp = stamp
        self.metrics_pub.publish(self._metrics_msg)


def spin(node: ControllerNode) -> None:
    """
    Run the node's periods with `spin_periodic`, its callbacks in between.

    The thread gets the real-time options (`configure_realtime`) before the executor
    is made, so that the executor's own timer thread inherits them; the housekeeping
    (`QuietTasks`) and then the garbage collector (`QuietCollector`) run only between
    periods, in the quiet time left; overruns are warned of once a second.
    """
    config = node.loop.config
    configure_realtime(node, config.values)
    tasks = QuietTasks(node.housekeeping)
    with serving(node, config.executor) as executor, QuietCollector() as collector:
        spin_periodic(executor, node.period_s, node.run_period, lambda: running(node),
                      between=lambda quiet_s: collector(tasks(quiet_s)),
                      warn=node.get_logger().warning)


def main(argv: list[str] | None = None) -> int:
    """Run the node until Ctrl-C or SIGTERM; publish zero velocities once before exiting."""
    return run_node(CONTROLLER_NODE, __doc__.strip().split('\n\n')[0],
                    CONTROLLER_PARAMETERS, lambda: ControllerNode(own_timer=False),
                    (StartupError,),
                    lambda node: node.publish_final(), argv,
                    spin=spin, interrupt_raises=False)


if __name__ == '__main__':
    sys.exit(main())
